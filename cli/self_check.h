#pragma once
// `meshret self-check`: a short end-to-end check of the build on this machine: the autograd
// engine computes known gradients and trains a small network until its loss falls.

#include <iosfwd>

namespace meshret::cli {

// Prints what it checks to `out`; returns 0 when everything passed, 1 otherwise.
int run_self_check(std::ostream& out);

}  // namespace meshret::cli
