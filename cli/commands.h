#pragma once
// The meshret program's commands; each takes its own argv (argv[0] is the command's name) and
// returns the exit code. Errors are printed to stderr. One file each: cli/train_command.cpp,
// cli/retarget_command.cpp, cli/inspect_command.cpp, cli/eval_command.cpp, cli/demo_command.cpp
// (what they share: cli/command_common.h); render, synth and self-check have their own headers.

namespace meshret::cli {

int run_train_command(int argc, char** argv);
int run_retarget_command(int argc, char** argv);
int run_inspect_command(int argc, char** argv);
int run_eval_command(int argc, char** argv);
int run_demo_command(int argc, char** argv);

}  // namespace meshret::cli
