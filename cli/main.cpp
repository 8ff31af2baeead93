// meshret: the command-line program. `meshret --help` lists the commands.
#include <cstring>
#include <iostream>
#include <string>

#include "cli/commands.h"
#include "cli/render_command.h"
#include "cli/self_check.h"
#include "cli/synth_command.h"
#include "train/distributed.h"

namespace {

const char* kUsage = R"(meshret: geometry-aware motion retargeting (MeshRet, NeurIPS 2024) in C++.

Moves a motion from one skinned character to another while keeping the contacts between body
parts and avoiding interpenetration.

usage: meshret <command> [options]        meshret <command> --help for a command's options

commands:
  self-check   checks this build: known gradients, and a small network trained until its loss
               falls (deterministic); exits non-zero on failure
  demo         the main job on the embedded synthetic characters: data, training, the table
  train        train a model on a dataset folder
  retarget     retarget a BVH clip from one character to another (a model, or --method copy)
  eval         the evaluation table of a model against Copy
  inspect      what meshret makes of a character or a motion file
  render       a picture of a motion on a character: chosen frames, front and side
  synth        write a synthetic dataset: characters, contact-rich clips and their ground truth

examples:
  meshret demo
  meshret inspect character.npz
  meshret train --data DIR --preset small --steps 2000 --out runs/mine
  meshret retarget --model runs/mine/checkpoint.ckpt --source a.npz --target b.npz \
      --motion in.bvh --out out.bvh
)";

}  // namespace

int run_command(int argc, char** argv);

int main(int argc, char** argv) {
  // Under mpirun or srun: one rank of a data-parallel run (train/distributed.h); else nothing.
  meshret::cli::distributed::start(&argc, &argv);
  const int code = run_command(argc, argv);
  meshret::cli::distributed::finish();
  return code;
}

int run_command(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  if (command == "self-check") {
    if (argc > 2 && (!std::strcmp(argv[2], "--help") || !std::strcmp(argv[2], "-h"))) {
      std::cout << "usage: meshret self-check\n\nRuns a short check of this build (under a minute) and prints what "
                   "it checked; exit code 0 when it passed.\n";
      return 0;
    }
    return meshret::cli::run_self_check(std::cout);
  }
  if (command == "synth") return meshret::cli::run_synth_command(argc - 1, argv + 1);
  if (command == "train") return meshret::cli::run_train_command(argc - 1, argv + 1);
  if (command == "retarget") return meshret::cli::run_retarget_command(argc - 1, argv + 1);
  if (command == "inspect") return meshret::cli::run_inspect_command(argc - 1, argv + 1);
  if (command == "render") return meshret::cli::run_render_command(argc - 1, argv + 1);
  if (command == "eval") return meshret::cli::run_eval_command(argc - 1, argv + 1);
  if (command == "demo") return meshret::cli::run_demo_command(argc - 1, argv + 1);
  std::cerr << "meshret: unknown command '" << command << "'; meshret --help lists the commands\n";
  return 2;
}
