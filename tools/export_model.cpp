// A training checkpoint's weights alone, for shipping (models/, README "The shipped model"):
// the model's parameters and the checkpoint's metadata, without the optimiser, discriminator and
// sampler state that only resuming needs. `meshret retarget --model OUT` reads it as it reads
// the checkpoint.
//
//   export_model RUN/checkpoint.ckpt OUT.ckpt
#include <cstdio>
#include <exception>

#include "train/trainer.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: export_model RUN/checkpoint.ckpt OUT.ckpt\n");
    return 2;
  }
  try {
    meshret::cli::export_model(argv[1], argv[2]);
    const meshret::cli::LoadedModel m = meshret::cli::load_model(argv[2]);
    std::printf("wrote %s: the %s model after %lld steps, %lld parameters\n", argv[2], m.config.preset.c_str(),
                (long long)m.step, (long long)m.model->parameter_count());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "export_model: %s\n", e.what());
    return 1;
  }
}
