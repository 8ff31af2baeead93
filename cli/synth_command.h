// `meshret synth`: writes a synthetic dataset folder (synth/dataset.h; layout in synth/README.md).
#pragma once

namespace meshret::cli {

// argv[0] is "synth"; returns the process exit code (0 success, 1 failure, 2 bad usage).
int run_synth_command(int argc, char** argv);

}  // namespace meshret::cli
