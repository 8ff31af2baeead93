// A training checkpoint's weights alone, for shipping (models/, README "The shipped model"):
// the model's parameters and the checkpoint's metadata, without the optimiser, discriminator and
// sampler state that only resuming needs. `meshret retarget --model OUT` reads it as it reads
// the checkpoint.
//
//   export_model RUN/checkpoint.ckpt OUT.ckpt
#include <cstdio>
#include <string>

#include "cli/args.h"
#include "train/trainer.h"

int main(int argc, char** argv) {
  const char* usage = "usage: export_model RUN/checkpoint.ckpt OUT.ckpt\n";
  return meshret::cli::run_tool("export_model", [&] {
    const meshret::cli::Args args(argc, argv, 1, {}, {}, 2);
    if (args.help()) return std::printf("%s", usage), 0;
    if (args.positional().size() != 2) return std::fprintf(stderr, "%s", usage), 2;
    const std::string& in = args.positional()[0];
    const std::string& out = args.positional()[1];
    meshret::train::export_model(in, out);
    const meshret::train::LoadedModel m = meshret::train::load_model(out);
    std::printf("wrote %s: the %s model after %lld steps, %lld parameters\n", out.c_str(), m.config.preset.c_str(),
                (long long)m.step, (long long)m.model->parameter_count());
    return 0;
  });
}
