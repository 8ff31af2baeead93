#pragma once
// `meshret self-check`: a short end-to-end check of the build on this machine: the autograd
// engine computes known gradients and trains a small network until its loss falls.

#include <iosfwd>

namespace meshret::cli {

// Prints what it checks to `out`; returns 0 when everything passed, 1 otherwise.
int run_self_check(std::ostream& out);

// The command: argv[0] is "self-check"; with --help (or -h) as argv[1] prints the usage and
// returns 0, else runs run_self_check(std::cout) (further arguments are ignored).
int run_self_check_command(int argc, char** argv);

}  // namespace meshret::cli
