#pragma once
// What several of the meshret program's commands share: the error guard around a command's body,
// and the refinement's flags (retarget and eval), their help text and their reading.

#include <cstdint>
#include <exception>
#include <iostream>
#include <set>
#include <string>

#include "cli/args.h"
#include "meshret/retarget.h"
#include "train/distributed.h"

namespace meshret::cli {

// Runs a command body, turning errors into a message and exit code 1.
template <typename F>
int guarded(const char* command, F body) {
  try {
    return body();
  } catch (const std::exception& e) {
    if (train::distributed::size() > 1) {
      // One rank's failure (bad input, a non-finite loss) must stop the others, which would
      // otherwise wait for it in the next sum forever.
      std::cerr << "meshret " << command << " (rank " << train::distributed::rank() << " of "
                << train::distributed::size() << "): " << e.what() << "\n"
                << std::flush;
      train::distributed::abort_all(1);
    }
    std::cerr << "meshret " << command << ": " << e.what() << "\n";
    return 1;
  }
}

// "N frames/s" (one decimal below 100, whole frames from there: never an exponent), or how short
// the time was when it is too short to give a rate (plain Copy).
std::string frame_rate(int64_t frames, double seconds);

// The refinement's flags, shared by retarget and eval: their help text, and `flags` with them added.
extern const char* kRefineHelp;
std::set<std::string> with_refine_flags(std::set<std::string> flags);

// The refinement's settings from the flags (iterations from --refine, `fallback` without it).
RetargetOptions retarget_options(const Args& args, int fallback);

}  // namespace meshret::cli
