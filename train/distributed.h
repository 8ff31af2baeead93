#pragma once
// Data-parallel training over MPI (issue 30), behind an interface that is the same with and
// without it: a build without MPI, or a process not started by an MPI launcher (mpirun, srun),
// is one rank of one, and every call below is then a no-op. No networking of our own: the sums
// are MPI_Allreduce.
//
// The trainer uses it so that N ranks take the same steps as one process with the same global
// batch: every rank draws the whole batch from the seeded sampler and keeps its share, the loss
// terms are divided by the global counts, and the gradients are summed, one flat buffer per
// module and step, before every rank applies the same Adam step.

#include <string>
#include <vector>

namespace meshret::train::distributed {

// Starts MPI when the process was started by an MPI launcher (its environment says so) and this
// build has MPI; safe to call more than once. Returns false when running as a single process.
bool start(int* argc, char*** argv);
void finish();  // MPI_Finalize, when start() started it

int rank();  // 0 without MPI
int size();  // 1 without MPI
bool is_root();

// In-place sums over the ranks (every rank gets the same result).
void sum(std::vector<float>& values);
void sum(std::vector<double>& values);
double max(double value);
void barrier();

// Every rank's text, in rank order, at rank 0 (the others get an empty list).
std::vector<std::string> gather_at_root(const std::string& mine);

// Ends every rank, after `message` was printed by the caller: a failure one rank sees (bad
// input, a non-finite loss) must not leave the others waiting in a sum forever.
[[noreturn]] void abort_all(int code);

// Which windows of a global batch of `global` this rank computes: [first, first + count).
struct Share {
  int first = 0, count = 0;
};
Share share_of(int global);

}  // namespace meshret::train::distributed
