#pragma once
// The meshret program's commands; each takes its own argv (argv[0] is the command's name) and
// returns the exit code. Errors are printed to stderr.

namespace meshret::cli {

int run_train_command(int argc, char** argv);
int run_retarget_command(int argc, char** argv);
int run_inspect_command(int argc, char** argv);
int run_eval_command(int argc, char** argv);
int run_demo_command(int argc, char** argv);

}  // namespace meshret::cli
