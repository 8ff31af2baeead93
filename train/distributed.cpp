#include "train/distributed.h"

#include <algorithm>
#include <cstdlib>

#ifdef MESHRET_WITH_MPI
#include <mpi.h>
#endif

namespace meshret::train::distributed {

namespace {
bool g_started = false;
int g_rank = 0, g_size = 1;

#ifdef MESHRET_WITH_MPI
// mpirun (Open MPI) and srun (Slurm, through PMI or PMIx) say so in the environment; a plain
// process is left alone, so that a build with MPI costs a single-machine user nothing.
bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(name)) return true;
  return false;
}
#endif
}  // namespace

bool start(int* argc, char*** argv) {
#ifdef MESHRET_WITH_MPI
  if (g_started || !launched_by_mpi()) return g_started;
  int provided = 0;
  // OpenMP threads compute inside a rank; only the main thread calls MPI.
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  // MPI's default error handler stays: a failed call (a peer that died) ends every rank.
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  g_started = true;
  return true;
#else
  (void)argc, (void)argv;
  return false;
#endif
}

void finish() {
#ifdef MESHRET_WITH_MPI
  if (g_started) MPI_Finalize();
#endif
  g_started = false;
}

int rank() { return g_rank; }
int size() { return g_size; }
bool is_root() { return g_rank == 0; }

#ifdef MESHRET_WITH_MPI
namespace {
template <typename T>
void sum_over_ranks(std::vector<T>& values, MPI_Datatype type) {
  if (g_size > 1) MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), type, MPI_SUM, MPI_COMM_WORLD);
}
}  // namespace
void sum(std::vector<float>& values) { sum_over_ranks(values, MPI_FLOAT); }
void sum(std::vector<double>& values) { sum_over_ranks(values, MPI_DOUBLE); }
#else
void sum(std::vector<float>&) {}
void sum(std::vector<double>&) {}
#endif

double max(double value) {
#ifdef MESHRET_WITH_MPI
  if (g_size > 1) MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
#endif
  return value;
}

std::vector<std::string> gather_at_root(const std::string& mine) {
#ifdef MESHRET_WITH_MPI
  if (g_size > 1) {
    int length = int(mine.size());
    std::vector<int> lengths(static_cast<size_t>(g_size)), offsets(static_cast<size_t>(g_size), 0);
    MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    int total = 0;
    for (int r = 0; r < g_size; ++r) offsets[size_t(r)] = total, total += lengths[size_t(r)];
    std::string all(g_rank == 0 ? size_t(total) : 0, '\0');
    MPI_Gatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR, 0,
                MPI_COMM_WORLD);
    std::vector<std::string> texts;
    if (g_rank == 0)
      for (int r = 0; r < g_size; ++r) texts.push_back(all.substr(size_t(offsets[size_t(r)]), size_t(lengths[size_t(r)])));
    return texts;
  }
#endif
  return {mine};
}

void barrier() {
#ifdef MESHRET_WITH_MPI
  if (g_size > 1) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

void abort_all(int code) {
#ifdef MESHRET_WITH_MPI
  if (g_started && g_size > 1) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

Share share_of(int global) {
  // The first (global % size) ranks take one window more.
  const int base = global / g_size, extra = global % g_size;
  Share s;
  s.count = base + (g_rank < extra ? 1 : 0);
  s.first = g_rank * base + std::min(g_rank, extra);
  return s;
}

}  // namespace meshret::train::distributed
