// meshret: the command-line program. `meshret --help` lists the commands.
#include <algorithm>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>

#include "cli/commands.h"
#include "cli/render_command.h"
#include "cli/self_check.h"
#include "cli/synth_command.h"
#include "train/distributed.h"

namespace {

// The program's commands, in the order `meshret --help` lists them: the name, the line of the
// list, and the runner, which takes the command's own argv (argv[0] is its name) and returns the
// exit code. The dispatch and the usage text are both made from this table.
struct Command {
  const char* name;
  const char* description;
  int (*run)(int argc, char** argv);
};

const Command kCommands[] = {
    {"self-check",
     "checks this build: known gradients, and a small network trained until its loss falls (deterministic); exits "
     "non-zero on failure",
     meshret::cli::run_self_check_command},
    {"demo", "the main job on the embedded synthetic characters: data, training, the table",
     meshret::cli::run_demo_command},
    {"train", "train a model on a dataset folder", meshret::cli::run_train_command},
    {"retarget", "retarget a BVH clip from one character to another (a model, or --method copy)",
     meshret::cli::run_retarget_command},
    {"eval", "the evaluation table of a model against Copy", meshret::cli::run_eval_command},
    {"inspect", "what meshret makes of a character or a motion file", meshret::cli::run_inspect_command},
    {"render", "a picture of a motion on a character: chosen frames, front and side",
     meshret::cli::run_render_command},
    {"synth", "write a synthetic dataset: characters, contact-rich clips and their ground truth",
     meshret::cli::run_synth_command},
};

const char* kAbout = R"(meshret: geometry-aware motion retargeting (MeshRet, NeurIPS 2024) in C++.

Moves a motion from one skinned character to another while keeping the contacts between body
parts and avoiding interpenetration.

usage: meshret <command> [options]        meshret <command> --help for a command's options
)";

const char* kExamples = R"(examples:
  meshret demo
  meshret inspect character.npz
  meshret train --data DIR --preset small --steps 2000 --out runs/mine
  meshret retarget --model runs/mine/checkpoint.ckpt --source a.npz --target b.npz \
      --motion in.bvh --out out.bvh
)";

// The usage text: kAbout, the commands of kCommands (each name in a column of its own, the
// description wrapped at 95 columns), kExamples.
void print_usage(std::ostream& out) {
  constexpr size_t kDescriptionColumn = 15, kWidth = 95;
  out << kAbout << "\ncommands:\n";
  for (const Command& c : kCommands) {
    std::string line = std::string("  ") + c.name;
    line.append(std::max(kDescriptionColumn, line.size() + 2) - line.size(), ' ');  // two spaces at least
    bool empty = true;  // no word of the description on `line` yet
    std::istringstream words(c.description);
    for (std::string word; words >> word;) {
      if (!empty && line.size() + 1 + word.size() > kWidth) {
        out << line << "\n";
        line.assign(kDescriptionColumn, ' ');
        empty = true;
      }
      line += (empty ? "" : " ") + word;
      empty = false;
    }
    out << line << "\n";
  }
  out << "\n" << kExamples;
}

}  // namespace

int run_command(int argc, char** argv);

int main(int argc, char** argv) {
  // Under mpirun or srun: one rank of a data-parallel run (train/distributed.h); else nothing.
  meshret::train::distributed::start(&argc, &argv);
  const int code = run_command(argc, argv);
  meshret::train::distributed::finish();
  return code;
}

int run_command(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    print_usage(std::cout);
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  for (const Command& c : kCommands)
    if (command == c.name) return c.run(argc - 1, argv + 1);
  std::cerr << "meshret: unknown command '" << command << "'; meshret --help lists the commands\n";
  return 2;
}
