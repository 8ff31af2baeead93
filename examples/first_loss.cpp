// The method in twenty lines, for reading (docs/DESIGN.md, "A first reading"): two characters
// and a clip from files, the `tiny` network, one forward pass and the training loss on one
// 30-frame window, and the gradient that one Adam step would follow.
//
//   build/examples/first_loss SOURCE.npz TARGET.npz CLIP.bvh   (the clip performed by SOURCE)
#include <cmath>
#include <cstdio>
#include <exception>

#include "formats/character_npz.h"
#include "meshret/evaluate.h"
#include "meshret/losses.h"

using namespace meshret;

// A character file, checked and made ready for the method (sensors, rig, geometry features).
PreparedCharacter load(const char* path) {
  const geo::CharacterLoadResult r = geo::load_character_npz(path);
  AG_CHECK(r.ok(), r.error);
  return prepare_character(r.character, path, path);
}

int main(int argc, char** argv) try {
  AG_CHECK(argc == 4, "usage: first_loss SOURCE.npz TARGET.npz CLIP.bvh");
  const PreparedCharacter source = load(argv[1]), target = load(argv[2]);
  const geo::MixamoClip window = geo::clip_frames(load_clip(argv[3]), 0, 30);  // at 30 fps
  const int64_t T = window.frame_count();

  // One sample: the source's window as 6-D rotations and root positions, the two bodies.
  Sample<float> sample = sample_of(source, target);
  sample.q_source = ag::reshape(clip_rot6d(window), {1, T, kJoints, 6});
  sample.root_source = Tensor<float>::empty({1, T, 3});
  for (int64_t t = 0; t < T; ++t)
    for (int k = 0; k < 3; ++k) sample.root_source.data()[3 * t + k] = float(window.root(t, k));

  ag::Rng rng(1);
  MeshRetModel<float> model(ModelConfig::from_preset("tiny"), default_sensor_coords(), rng);
  LossTerms<float> loss = generator_loss<float>(model, nullptr, {sample});  // forward + loss
  loss.total.backward();                                                           // every gradient

  double norm = 0;
  for (const auto& [name, p] : model.named_parameters())
    for (const float g : p->grad().to_vector()) norm += double(g) * g;
  std::printf("%lld frames, %lld DMI pairs: loss %.4f (rec %.4f, dmi %.4f), |gradient| %.4g over %lld parameters\n",
              (long long)T, (long long)loss.dmi_pairs, loss.total.item(), loss.rec.item(), loss.dmi.item(),
              std::sqrt(norm), (long long)model.parameter_count());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "first_loss: %s\n", e.what());
  return 1;
}
