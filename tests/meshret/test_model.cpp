// The network and the losses: presets, shapes, losses at their minimum, the adversarial terms
// by hand, a gradient check of the whole generator loss (tiny preset, double), and one
// training step of the paper preset.
#include <doctest/doctest.h>

#include <Eigen/Dense>

#include "meshret/losses.h"
#include "nn/optim.h"
#include "tests/autograd/gradcheck.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;

namespace {

template <typename T>
struct World {
  geo::Character source, target;
  SensorSet sensors_source, sensors_target;
  Rig<T> rig_source, rig_target;
  World(double girth_source, double girth_target) {
    source = geo_test::synth_character(girth_source);
    target = geo_test::synth_character(girth_target);
    REQUIRE(geo::finalize_character(source).empty());
    REQUIRE(geo::finalize_character(target).empty());
    sensors_source = derive_sensors(source);
    sensors_target = derive_sensors(target);
    rig_source = make_rig<T>(source, sensors_source);
    rig_target = make_rig<T>(target, sensors_target);
  }
  // B windows of T frames of random small rotations around the rest pose.
  Sample<T> sample(ag::Rng& rng, int64_t B, int64_t frames) const {
    Sample<T> s;
    s.source = &source, s.target = &target, s.rig_source = &rig_source, s.rig_target = &rig_target;
    s.geometry_source = geometry_features<T>(source, sensors_source);
    s.geometry_target = geometry_features<T>(target, sensors_target);
    s.q_source = Tensor<T>::zeros({B, frames, 22, 6});
    for (int64_t i = 0; i < B * frames * 22; ++i) {
      s.q_source.data()[i * 6] = 1, s.q_source.data()[i * 6 + 4] = 1;
      for (int k = 0; k < 6; ++k) s.q_source.data()[i * 6 + k] += T(0.2 * rng.normal());
    }
    s.root_source = Tensor<T>::zeros({B, frames, 3});
    for (int64_t i = 0; i < B * frames; ++i) s.root_source.data()[i * 3 + 1] = T(source.rest_joints(0, 1));
    return s;
  }
};

}  // namespace

TEST_CASE("model presets") {
  const ModelConfig paper = ModelConfig::from_preset("paper");
  CHECK(paper.d_model == 256);
  CHECK(paper.encoder_layers == 8);
  CHECK(paper.decoder_layers == 8);
  CHECK(paper.heads == 4);
  CHECK(paper.ff == 1024);
  CHECK(paper.activation == "gelu");
  CHECK(paper.head == "residual");
  CHECK(paper.dropout == 0.1);
  CHECK(paper.dmi_sensor_widths == std::vector<int64_t>{8, 8, 8, 16});
  CHECK(paper.dmi_frame_widths == std::vector<int64_t>{32, 64, 128, 256});
  CHECK(paper.window == 30);
  CHECK(paper.pairs_per_part == 20);
  CHECK(paper.describe().find("preset=paper d_model=256") == 0);
  CHECK_THROWS_WITH_AS(ModelConfig::from_preset("huge"), doctest::Contains("unknown model preset 'huge'"), ag::Error);
  for (const std::string& name : ModelConfig::preset_names()) {
    ag::Rng rng(1);
    MeshRetModel<float> model(ModelConfig::from_preset(name), default_sensor_coords(), rng);
    MESSAGE(name << ": " << model.parameter_count() << " parameters");
    CHECK(model.parameter_count() > 0);
  }
}

TEST_CASE("the losses are at their minimum where they should be") {
  World<double> w(1.0, 1.0);
  ag::Rng rng(2);
  const Sample<double> s = w.sample(rng, 1, 3);
  CHECK(loss_rec(s.q_source, s.q_source).item() == 0);
  // The same motion on the same character: every DMI pair agrees (cosine 1).
  const int64_t N = 3;
  const Tensor<double> G = pose_skeleton(w.rig_source, rot6d_to_matrix(ag::reshape(s.q_source, {N, 22, 6})),
                                         ag::reshape(s.root_source, {N, 3}));
  const PosedSensors<double> posed = pose_sensors(w.rig_source, G);
  const DmiPairs pairs = select_pairs(posed.p, w.rig_source.valid, make_dmi_layout(w.sensors_source.coords));
  std::array<Tensor<double>, kGroups> d;
  for (int g = 0; g < kGroups; ++g) d[g] = pair_vectors(posed, pairs.groups[g]);
  CHECK(loss_dmi(d, d, pairs, 1).item() == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(loss_dmi(d, d, pairs, 3).item() == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(pairs.valid_count() > 1000);
  CHECK(loss_ee(end_effector_rotations(G), end_effector_rotations(G)).item() == 0);
  // Opposite pair vectors give 2 per group (1 - cos = 2 on every pair), whatever the pair counts.
  std::array<Tensor<double>, kGroups> flipped;
  for (int g = 0; g < kGroups; ++g) flipped[g] = ag::neg(d[g]);
  CHECK(loss_dmi(d, flipped, pairs, 1).item() == doctest::Approx(2.0 * kGroups));
  CHECK(loss_dmi(d, flipped, pairs, 3).item() == doctest::Approx(2.0 * kGroups));
  // Per sample, then per batch: flipping only the first of 3 frames (samples of one frame) gives
  // 2/3 per group; the pooled mean of the old loss would weigh frames by their pair counts.
  std::array<Tensor<double>, kGroups> first_flipped;
  for (int g = 0; g < kGroups; ++g) {
    const int64_t per_frame = d[g].numel() / N;
    std::vector<double> v(d[g].data(), d[g].data() + d[g].numel());
    for (int64_t k = 0; k < per_frame; ++k) v[k] = -v[k];
    first_flipped[g] = Tensor<double>::from_values(d[g].shape(), v);
  }
  CHECK(loss_dmi(d, first_flipped, pairs, 3).item() == doctest::Approx(2.0 * kGroups / 3));
  // Copy on the same body: every term of the generator loss is zero.
  const std::vector<Sample<double>> batch{w.sample(rng, 2, 4)};
  PreparedBatch<double> prepared;
  prepare_batch(batch, make_dmi_layout(w.sensors_source.coords), prepared);
  const LossTerms<double> copy = prediction_loss<double>(batch[0].q_source, prepared, batch, nullptr);
  CHECK(copy.rec.item() == 0);
  CHECK(copy.spine.item() == 0);
  CHECK(copy.dmi.item() == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(copy.ee_velocity.item() == doctest::Approx(0.0).epsilon(1e-14));
  CHECK(copy.global_pose.item() == doctest::Approx(0.0).epsilon(1e-14));
  CHECK(copy.total.item() == doctest::Approx(0.0).epsilon(1e-10));
}

TEST_CASE("output gradient norms: zero at the optimum, the DMI term's nonzero across bodies") {
  ag::Rng rng(9);
  for (double girth : {1.0, 1.6}) {
    World<double> w(1.0, girth);
    const Sample<double> s = w.sample(rng, 2, 3);
    const std::vector<Sample<double>> batch{s};
    PreparedBatch<double> p;
    prepare_batch(batch, make_dmi_layout(w.sensors_source.coords), p);
    // Copy's prediction: the source rotations themselves.
    const std::array<double, LossWeights::kTerms> g =
        output_gradient_norms<double>(s.q_source, p, batch, nullptr, LossWeights{});
    INFO("target girth ", girth);
    CHECK(g[0] == 0);      // rec
    CHECK(g[2] == 0);      // adv, without a discriminator
    CHECK(g[4] == 0);      // spine
    CHECK(g[5] < 1e-12);   // global pose: the same local rotations give the same world rotations
    if (girth == 1.0) {
      CHECK(g[1] < 1e-6);  // dmi: the same body, every pair agrees
      CHECK(g[3] < 1e-9);  // velocity: the same sensors move the same way
    } else {
      CHECK(g[1] > 1e-3);
    }
  }
}

TEST_CASE("adversarial losses by hand") {
  using T = Tensor<double>;
  CHECK(loss_adv_generator(T::zeros({4})).item() == doctest::Approx(std::log(2.0)));
  CHECK(loss_adv_discriminator(T::zeros({4}), T::zeros({4})).item() == doctest::Approx(2 * std::log(2.0)));
  // A confident, correct discriminator: real +20, fake -20.
  CHECK(loss_adv_discriminator(T::full({2}, 20.0), T::full({2}, -20.0)).item() ==
        doctest::Approx(2 * std::log1p(std::exp(-20.0))));
  CHECK(loss_adv_generator(T::full({2}, -800.0)).item() == doctest::Approx(800.0));  // no overflow
  CHECK(softplus(T::full({1}, 800.0)).item() == doctest::Approx(800.0));
}

ModelConfig residual_tiny() {
  ModelConfig c = ModelConfig::from_preset("tiny");
  c.head = "residual";
  return c;
}

TEST_CASE("an untrained model with the residual head stays close to Copy; shapes") {
  World<float> w(1.0, 1.6);
  ag::Rng rng(3);
  MeshRetModel<float> model(residual_tiny(), default_sensor_coords(), rng);
  const Sample<float> s = w.sample(rng, 2, 5);
  const LossTerms<float> terms = generator_loss<float>(model, nullptr, {s});
  CHECK(terms.q_pred.shape() == ag::Shape{2, 5, 22, 6});
  CHECK(terms.rec.item() < 1e-3);
  CHECK(std::isfinite(terms.total.item()));
  CHECK(terms.dmi.item() > 0);
  CHECK(terms.dmi.item() < 2.0 * kGroups);
  CHECK(terms.dmi_pairs > 0);
}

TEST_CASE("gradient check of the whole generator loss, tiny preset, double") {
  World<double> w(1.0, 1.4);
  ag::Rng rng(4);
  ModelConfig config = ModelConfig::from_preset("tiny");
  std::vector<SensorCoord> coords;  // fewer sensors keep the check fast: l = 0.5 and phi in {0, pi}
  for (const SensorCoord& c : default_sensor_coords())
    if (c.l == 0.5 && (c.phi == 0 || std::abs(c.phi - M_PI) < 1e-12)) coords.push_back(c);
  World<double> small_world(1.0, 1.4);
  small_world.sensors_source = derive_sensors(small_world.source, coords);
  small_world.sensors_target = derive_sensors(small_world.target, coords);
  small_world.rig_source = make_rig<double>(small_world.source, small_world.sensors_source);
  small_world.rig_target = make_rig<double>(small_world.target, small_world.sensors_target);
  config.pairs_per_part = 2;
  MeshRetModel<double> model(config, coords, rng);
  ag::Rng drng(5);
  nn::TemporalDiscriminator<double> disc(22 * 6, {4}, drng);
  const Sample<double> s = small_world.sample(rng, 1, 4);
  // Perturb the head so that the loss depends on every layer at the checked point.
  for (int64_t i = 0; i < model.parameter("head.weight").numel(); ++i) model.parameter("head.weight").data()[i] *= 30;
  std::vector<std::pair<std::string, Tensor<double>*>> params = model.named_parameters();
  for (auto& p : disc.named_parameters()) params.push_back(p);
  std::vector<Tensor<double>> values;
  for (auto& [name, p] : params) values.push_back(*p);
  auto f = [&](const std::vector<Tensor<double>>& x) {
    for (size_t k = 0; k < params.size(); ++k) *params[k].second = x[k];
    return generator_loss(model, &disc, {s}).total;
  };
  auto result = ag::testing::gradcheck(f, values, {.step = 1e-6, .tolerance = 1e-5, .max_elements = 3});
  INFO(result.message, " (input ", params[std::max(0, result.worst_input)].first, ")");
  CHECK(result.ok);
}

TEST_CASE("the paper preset runs one training step on a short window") {
  World<float> w(1.0, 1.5);
  ag::Rng rng(6);
  MeshRetModel<float> model(ModelConfig::from_preset("paper"), default_sensor_coords(), rng);
  nn::TemporalDiscriminator<float> disc(22 * 6, ModelConfig::from_preset("paper").discriminator_channels, rng);
  nn::Adam<float> adam(model.named_parameters(), nn::AdamOptions{.lr = 1e-4});
  const Sample<float> s = w.sample(rng, 1, 4);
  const std::vector<float> before = model.parameter("dmi.left_forearm.per_sensor.blocks.0.0.weight").to_vector();
  LossTerms<float> terms = generator_loss(model, &disc, {s});
  CHECK(std::isfinite(terms.total.item()));
  terms.total.backward();
  int with_grad = 0;
  for (auto& [name, p] : model.named_parameters()) with_grad += p->has_grad();
  CHECK(with_grad == int(model.named_parameters().size()));
  adam.step();
  CHECK(model.parameter("dmi.left_forearm.per_sensor.blocks.0.0.weight").to_vector() != before);
  MESSAGE("paper preset: " << model.parameter_count() << " parameters, loss " << terms.total.item());
}

TEST_CASE("a model configuration reads back from its description") {
  for (const std::string& name : ModelConfig::preset_names()) {
    const ModelConfig c = ModelConfig::from_preset(name);
    CHECK(ModelConfig::from_description(c.describe()).describe() == c.describe());
    CHECK(c.extra_inputs == (name == "paper"));
    CHECK(c.as_released == (name == "paper"));
  }
  // A description from before extra_inputs and as_released existed reads as without them.
  CHECK_FALSE(ModelConfig::from_description("preset=paper d_model=256").extra_inputs);
  CHECK_FALSE(ModelConfig::from_description("preset=paper d_model=256").as_released);
  CHECK(ModelConfig::from_description("preset=tiny as_released=1").as_released);
  CHECK_THROWS_WITH_AS(ModelConfig::from_description("as_released=2"), doctest::Contains("as_released=2"), ag::Error);
  CHECK(ModelConfig::from_description("preset=small extra_inputs=1").extra_inputs);
  CHECK_THROWS_WITH_AS(ModelConfig::from_description("extra_inputs=yes"), doctest::Contains("extra_inputs=yes"),
                       ag::Error);
  CHECK_THROWS_WITH_AS(ModelConfig::from_description("d_model=abc"), doctest::Contains("bad value 'abc' for d_model"),
                       ag::Error);
  CHECK_THROWS_WITH_AS(ModelConfig::from_description("colour=red"), doctest::Contains("unknown key 'colour'"),
                       ag::Error);
}

TEST_CASE("Adam steps on one window through a fresh network lower the generator loss below Copy's") {
  // The training loop's claim in miniature: the losses' gradients reach every layer and point
  // downhill. Copy (the untrained model) is the start; on a thin -> heavy pair it is not optimal.
  World<float> w(1.0, 1.6);
  ag::Rng rng(8);
  MeshRetModel<float> model(residual_tiny(), default_sensor_coords(), rng);
  model.eval();  // no dropout: the loss is a deterministic function of the weights
  const Sample<float> s = w.sample(rng, 2, 6);
  nn::Adam<float> adam(model.named_parameters(), nn::AdamOptions{.lr = 1e-3});
  double first = 0, last = 0, first_dmi = 0, last_dmi = 0;
  for (int step = 0; step <= 40; ++step) {
    LossTerms<float> terms = generator_loss<float>(model, nullptr, {s});
    if (step == 0) first = terms.total.item(), first_dmi = terms.dmi.item();
    last = terms.total.item(), last_dmi = terms.dmi.item();
    if (step == 40) break;
    terms.total.backward();
    adam.step();
    adam.zero_grad();
  }
  MESSAGE("generator loss " << first << " -> " << last << ", DMI " << first_dmi << " -> " << last_dmi);
  CHECK(last < first - 1e-3);
  CHECK(last_dmi < first_dmi);
}

TEST_CASE("either head copies the root rotation from the source") {
  World<float> w(1.0, 1.3);
  for (const char* head : {"absolute", "residual"}) {
    ag::Rng rng(11);
    ModelConfig c = ModelConfig::from_preset("tiny");
    c.head = head;
    MeshRetModel<float> model(c, default_sensor_coords(), rng);
    const Sample<float> s = w.sample(rng, 2, 4);
    const std::vector<float> q = predict(model, s).to_vector(), src = s.q_source.to_vector();
    INFO(head);
    for (int64_t n = 0; n < 2 * 4; ++n)
      for (int k = 0; k < 6; ++k) CHECK(q[n * 22 * 6 + k] == src[n * 22 * 6 + k]);
    CHECK(q != src);  // the other joints are predicted
  }
  ModelConfig bad = ModelConfig::from_preset("tiny");
  bad.head = "sideways";
  CHECK_THROWS_WITH_AS(bad.check(), doctest::Contains("head 'sideways'"), ag::Error);
}

TEST_CASE("pair features: unit direction and distance over the height") {
  const Tensor<double> d = Tensor<double>::from_values({2, 3}, {3, 0, 4, 0, 0, 0});
  const std::vector<double> f = pair_features(d, 10.0).to_vector();
  const std::vector<double> expected{0.6, 0, 0.8, 0.5, 0, 0, 0, 0};
  REQUIRE(f.size() == expected.size());
  for (size_t k = 0; k < f.size(); ++k) CHECK(f[k] == doctest::Approx(expected[k]));
}

TEST_CASE("the motion encoder's root is relative to the window's first frame") {
  World<double> w(1.0, 1.0);
  ag::Rng rng(12);
  const Sample<double> s = w.sample(rng, 2, 4);
  const Tensor<double> rel = with_relative_root(s.q_source);
  const Tensor<double> R = rot6d_to_matrix(ag::slice(rel, 2, 0, 1));  // [B, T, 1, 3, 3]
  for (int64_t b = 0; b < 2; ++b)  // the first frame's root is the identity
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) CHECK(R.data()[b * 4 * 9 + r * 3 + c] == doctest::Approx(r == c ? 1.0 : 0.0));
  // Turning every root of a window by the same rotation changes nothing.
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, 1, -0.2).normalized()).toRotationMatrix();
  std::vector<double> turned = s.q_source.to_vector();
  for (int64_t n = 0; n < 8; ++n)
    for (int c = 0; c < 2; ++c) {
      double* col = turned.data() + n * 22 * 6 + 3 * c;
      const Eigen::Vector3d v = turn * Eigen::Vector3d(col[0], col[1], col[2]);
      for (int k = 0; k < 3; ++k) col[k] = v[k];
    }
  const std::vector<double> a = rel.to_vector(),
                            b = with_relative_root(Tensor<double>::from_values(s.q_source.shape(), turned)).to_vector();
  for (size_t k = 0; k < a.size(); ++k) CHECK(a[k] == doctest::Approx(b[k]).epsilon(1e-9));
}

TEST_CASE("spine and end-effector velocity losses by hand") {
  using Td = Tensor<double>;
  const Td a = Td::zeros({1, 2, 22, 6});
  std::vector<double> v(2 * 22 * 6, 0.0);
  v[geo::Spine1 * 6 + 2] = 3;  // one value of one spine joint, frame 0: 9 / (2 x 3 x 6)
  v[geo::LeftHand * 6] = 5;    // not a spine joint
  CHECK(loss_spine(Td::from_values(a.shape(), v), a).item() == doctest::Approx(9.0 / 36));
  // Two sensors over 3 frames; the first moves 2 a frame along x, the root 1 a frame: relative
  // velocity (1, 0, 0), over the height 10 -> 0.1. The second moves with the root: 0.
  const Td p = Td::from_values({3, 2, 3}, {0, 0, 0, 0, 0, 0, 2, 0, 0, 1, 0, 0, 4, 0, 0, 2, 0, 0});
  const Td root = Td::from_values({3, 3}, {0, 0, 0, 1, 0, 0, 2, 0, 0});
  const std::vector<double> vel = sensor_velocities(p, root, {0, 1}, 1, 10.0).to_vector();
  REQUIRE(vel.size() == 2 * 2 * 3);
  const std::vector<double> expected{0.1, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 0, 0};
  for (size_t k = 0; k < vel.size(); ++k) CHECK(vel[k] == doctest::Approx(expected[k]));
  // The end-effector sensors: hands, shins and head, valid on both.
  const std::vector<int> bones{geo::LeftHand, geo::Spine, geo::Head, geo::LeftLeg, geo::RightFoot};
  CHECK(end_effector_sensors(bones, {1, 1, 1, 1, 1}, {1, 1, 0, 1, 1}) == std::vector<int64_t>{0, 3});
  // The extra input: every sensor on those bones, valid or not.
  CHECK(end_effector_input_sensors(bones) == std::vector<int64_t>{0, 2, 3});
}

TEST_CASE("the end-effector velocity input by hand: one per frame, the last repeated, 0 where invalid") {
  using Td = Tensor<double>;
  // Three sensors (a hand, the spine, the head) over 3 frames, the root still. The hand moves
  // 2 then 4 along y, the head 3 along z then stays; over the height 10. The head is invalid
  // in the second call.
  const std::vector<int> bones{geo::LeftHand, geo::Spine, geo::Head};
  std::vector<double> pv(3 * 3 * 3, 0.0);
  const double hand_y[3] = {0, 2, 6}, head_z[3] = {1, 4, 4};
  for (int t = 0; t < 3; ++t) pv[size_t(t * 9 + 0 * 3 + 1)] = hand_y[t], pv[size_t(t * 9 + 2 * 3 + 2)] = head_z[t];
  const Td p = Td::from_values({3, 3, 3}, pv), root = Td::zeros({3, 3});
  const Td all = end_effector_velocity_input(p, root, bones, {1, 1, 1}, 1, 10.0);
  REQUIRE(all.shape() == ag::Shape({1, 3, 2, 3}));  // [B, T, E = hand and head, 3]
  const std::vector<double> expected{0, 0.2, 0, 0, 0, 0.3,   // frame 0: x1 - x0
                                     0, 0.4, 0, 0, 0, 0,     // frame 1: x2 - x1
                                     0, 0.4, 0, 0, 0, 0};    // frame 2: frame 1's, repeated
  const std::vector<double> got = all.to_vector();
  for (size_t k = 0; k < got.size(); ++k) CHECK(got[k] == doctest::Approx(expected[k]));
  const std::vector<double> head_invalid = end_effector_velocity_input(p, root, bones, {1, 1, 0}, 1, 10.0).to_vector();
  CHECK(head_invalid[5] == 0);
  CHECK(head_invalid[1] == doctest::Approx(0.2));
  // One frame: no velocity to take, zeros of the right shape.
  const Td one = end_effector_velocity_input(Td::zeros({1, 3, 3}), Td::zeros({1, 3}), bones, {1, 1, 1}, 1, 10.0);
  CHECK(one.shape() == ag::Shape({1, 1, 2, 3}));
}

// The gradient check of the generator loss (no discriminator) with respect to `params`, at most
// max_elements entries of each.
void check_loss_gradients(MeshRetModel<double>& model, const std::vector<std::pair<std::string, Tensor<double>*>>& params,
                          const Sample<double>& s, int64_t max_elements) {
  std::vector<Tensor<double>> values;
  for (auto& [name, p] : params) values.push_back(*p);
  auto f = [&](const std::vector<Tensor<double>>& x) {
    for (size_t k = 0; k < params.size(); ++k) *params[k].second = x[k];
    return generator_loss<double>(model, nullptr, {s}).total;
  };
  auto result = ag::testing::gradcheck(f, values, {.step = 1e-6, .tolerance = 1e-5, .max_elements = max_elements});
  INFO(result.message, " (input ", params[std::max(0, result.worst_input)].first, ")");
  CHECK(result.ok);
}

TEST_CASE("the extra inputs (paper preset's): their gradients check, and the output depends on them") {
  World<double> w(1.0, 1.4);
  ag::Rng rng(12);
  ModelConfig config = ModelConfig::from_preset("tiny");
  config.extra_inputs = true;
  config.pairs_per_part = 2;
  std::vector<SensorCoord> coords;  // l = 0.5 and phi in {0, pi}, as in the whole-loss check above
  for (const SensorCoord& c : default_sensor_coords())
    if (c.l == 0.5 && (c.phi == 0 || std::abs(c.phi - M_PI) < 1e-12)) coords.push_back(c);
  w.sensors_source = derive_sensors(w.source, coords);
  w.sensors_target = derive_sensors(w.target, coords);
  w.rig_source = make_rig<double>(w.source, w.sensors_source);
  w.rig_target = make_rig<double>(w.target, w.sensors_target);
  MeshRetModel<double> model(config, coords, rng);
  CHECK(model.parameter("extra.ee_velocity.0.weight").shape() == ag::Shape({32, 5 * 2 * 3}));  // 5 bones x 2 sensors
  CHECK(model.parameter("extra.root_rotation.0.weight").shape() == ag::Shape({32, 6}));
  Sample<double> s = w.sample(rng, 1, 4);
  for (int64_t i = 0; i < 4; ++i) s.root_source.data()[i * 3] = 3.0 * double(i);  // the root walks along x
  PreparedSample<double> prepared;
  prepare_sample(s, model.layout(), prepared);
  REQUIRE(prepared.in.ee_velocity_source.shape() == ag::Shape({1, 4, 10, 3}));
  model.eval();
  const std::vector<double> base = model.forward(prepared.in).to_vector();
  Tensor<double> still = Tensor<double>::zeros(prepared.in.ee_velocity_source.shape());
  std::swap(prepared.in.ee_velocity_source, still);
  CHECK(model.forward(prepared.in).to_vector() != base);  // the velocities reach the output
  std::swap(prepared.in.ee_velocity_source, still);
  // Without the extra inputs a model ignores the field.
  ModelConfig plain_config = config;
  plain_config.extra_inputs = false;
  ag::Rng rng2(12);
  MeshRetModel<double> plain(plain_config, coords, rng2);
  CHECK(plain.parameter_count() < model.parameter_count());
  // The gradient of the loss through the extra MLPs, in train mode (dropout of the tiny preset: 0).
  model.train();
  for (int64_t i = 0; i < model.parameter("head.weight").numel(); ++i) model.parameter("head.weight").data()[i] *= 30;
  std::vector<std::pair<std::string, Tensor<double>*>> params;
  for (auto& p : model.named_parameters())
    if (p.first.rfind("extra.", 0) == 0) params.push_back(p);
  REQUIRE(params.size() == 12);  // per MLP: two linear layers and a LayerNorm, weight and bias each
  check_loss_gradients(model, params, s, 4);
}

TEST_CASE("a bone's place along its body part, by hand") {
  CHECK(sensor_bone_place(geo::Hips) == 0);
  CHECK(sensor_bone_place(geo::Spine2) == 3);
  CHECK(sensor_bone_place(geo::Neck) == 0);
  CHECK(sensor_bone_place(geo::Head) == 1);
  CHECK(sensor_bone_place(geo::LeftArm) == 0);  // the shoulder belongs to the torso here
  CHECK(sensor_bone_place(geo::RightHand) == 2);
  CHECK(sensor_bone_place(geo::LeftUpLeg) == 0);
  CHECK(sensor_bone_place(geo::RightFoot) == 2);
}

TEST_CASE("the released layout (paper's as_released): inputs, sizes, gradients, and the old layout unchanged") {
  ModelConfig config = ModelConfig::from_preset("tiny");
  config.pairs_per_part = 2;
  std::vector<SensorCoord> coords;  // l = 0.5 and phi in {0, pi}, as in the whole-loss check above
  for (const SensorCoord& c : default_sensor_coords())
    if (c.l == 0.5 && (c.phi == 0 || std::abs(c.phi - M_PI) < 1e-12)) coords.push_back(c);
  ModelConfig released_config = config;
  released_config.as_released = true;
  ag::Rng rng(21), rng2(21);
  MeshRetModel<double> ours(config, coords, rng), released(released_config, coords, rng2);
  // What each sensor reads: a forearm sensor at l = 0.5, phi = pi is (0.5, 0.5) per bone, or as
  // released (1.5, -1, 0) in the arm with the arm's embedding row.
  int64_t forearm = -1;
  for (size_t k = 0; k < coords.size(); ++k)
    if (coords[k].bone == geo::LeftForeArm && coords[k].phi > 1) forearm = int64_t(k);
  REQUIRE(forearm >= 0);
  CHECK(ours.embedding_rows()[size_t(forearm)] == geo::LeftForeArm);
  CHECK(released.embedding_rows()[size_t(forearm)] == int64_t(geo::BodyPart::LeftArm));
  CHECK(ours.sensor_coordinates()[size_t(2 * forearm)] == 0.5);
  CHECK(ours.sensor_coordinates()[size_t(2 * forearm + 1)] == doctest::Approx(0.5));
  CHECK(released.sensor_coordinates()[size_t(3 * forearm)] == 1.5);
  CHECK(released.sensor_coordinates()[size_t(3 * forearm + 1)] == doctest::Approx(-1));
  CHECK(released.sensor_coordinates()[size_t(3 * forearm + 2)] == doctest::Approx(0).scale(1));
  // Sizes: per-part embeddings (6 rows, not 22), two more pair inputs per per-sensor net, one
  // more geometry input per region.
  const int64_t e = config.bone_embedding, first_sensor = config.dmi_sensor_widths[0],
                first_geometry = config.geometry_widths[0];
  CHECK(released.parameter("bone_embedding.weight").shape() == ag::Shape({geo::kBodyParts, e}));
  CHECK(released.parameter_count() - ours.parameter_count() ==
        kGroups * 2 * first_sensor + 4 * first_geometry - (kJoints - geo::kBodyParts) * e);
  // The gradient of the whole loss in train mode reaches every parameter and checks (the tiny
  // preset's dropout is 0, so the positional-encoding dropout draws nothing).
  World<double> w(1.0, 1.4);
  w.sensors_source = derive_sensors(w.source, coords);
  w.sensors_target = derive_sensors(w.target, coords);
  w.rig_source = make_rig<double>(w.source, w.sensors_source);
  w.rig_target = make_rig<double>(w.target, w.sensors_target);
  const Sample<double> s = w.sample(rng, 1, 4);
  for (int64_t i = 0; i < released.parameter("head.weight").numel(); ++i)
    released.parameter("head.weight").data()[i] *= 30;
  check_loss_gradients(released, released.named_parameters(), s, 3);
  // The positional-encoding dropout alone: without transformer layers (whose own dropout would
  // draw too) two train-mode passes differ as released and agree in the old layout; in eval mode
  // it is the identity.
  for (const bool as_released : {false, true}) {
    ModelConfig dropped = config;
    dropped.as_released = as_released;
    dropped.dropout = 0.5;
    dropped.encoder_layers = dropped.decoder_layers = 0;
    ag::Rng rng3(22);
    MeshRetModel<double> noisy(dropped, coords, rng3);
    PreparedSample<double> prepared;
    prepare_sample(s, noisy.layout(), prepared);
    noisy.eval();
    CHECK(noisy.forward(prepared.in).to_vector() == noisy.forward(prepared.in).to_vector());
    noisy.train();
    CHECK((noisy.forward(prepared.in).to_vector() != noisy.forward(prepared.in).to_vector()) == as_released);
  }
}

TEST_CASE("a batch of independent samples: each term is the mean over the samples' windows") {
  World<double> w1(1.0, 1.4), w2(1.2, 1.0);
  ag::Rng rng(13);
  ag::Rng init(14);
  MeshRetModel<double> model(ModelConfig::from_preset("tiny"), default_sensor_coords(), init);
  model.eval();
  const Sample<double> a = w1.sample(rng, 1, 4), b = w2.sample(rng, 2, 4);
  const LossTerms<double> both = generator_loss<double>(model, nullptr, {a, b});
  const LossTerms<double> only_a = generator_loss<double>(model, nullptr, {a});
  const LossTerms<double> only_b = generator_loss<double>(model, nullptr, {b});
  CHECK(both.q_pred.shape() == ag::Shape{3, 4, 22, 6});
  CHECK(both.dmi_pairs == only_a.dmi_pairs + only_b.dmi_pairs);
  const auto mean = [](const Tensor<double>& x, const Tensor<double>& y) { return (x.item() + 2 * y.item()) / 3; };
  CHECK(both.total.item() == doctest::Approx(mean(only_a.total, only_b.total)).epsilon(1e-10));
  CHECK(both.dmi.item() == doctest::Approx(mean(only_a.dmi, only_b.dmi)).epsilon(1e-10));
  CHECK(both.ee_velocity.item() == doctest::Approx(mean(only_a.ee_velocity, only_b.ee_velocity)).epsilon(1e-10));
  CHECK(both.ee_velocity.item() > 0);
  CHECK(both.global_pose.item() > 0);
}

TEST_CASE("distillation loss: by hand, zero at its teacher, its gradients, and only where a sample has a teacher") {
  using Td = Tensor<double>;
  // Rotations: two 6-D values off by 0.3 and 0.4 among 1 x 1 x 22 x 6: (0.09 + 0.16) / 132.
  Td q = Td::zeros({1, 1, 22, 6}), teacher = Td::zeros({1, 1, 22, 6});  // tensors share storage when copied
  teacher.data()[5] = 0.3, teacher.data()[17] = 0.4;
  // Sensors: one of two moved by (0, 2, 0) cm with R = 4: (2/4)^2 over 2 sensors.
  Td p = Td::zeros({1, 2, 3}), p_teacher = Td::zeros({1, 2, 3});
  p_teacher.data()[4] = 2;
  CHECK(loss_distill(q, teacher, p, p_teacher, 4.0).item() == doctest::Approx(0.25 / 132 + 0.25 / 2));
  CHECK(loss_distill(teacher, teacher, p_teacher, p_teacher, 4.0).item() == 0);
  CHECK_THROWS_WITH_AS(loss_distill(q, teacher, p, p_teacher, 0.0), doctest::Contains("arm radius is 0"), ag::Error);
  ag::Rng rng(8);
  const Td a = ag::testing::random_tensor({1, 2, 22, 6}, rng), b = ag::testing::random_tensor({1, 2, 22, 6}, rng);
  const Td pa = ag::testing::random_tensor({2, 5, 3}, rng), pb = ag::testing::random_tensor({2, 5, 3}, rng);
  CHECK_GRADIENTS([&](const std::vector<Td>& x) { return loss_distill(x[0], b, x[1], pb, 3.0); }, {a, pa});

  // In the generator loss: a teacher equal to the prediction adds nothing; another one adds
  // weight x loss_distill, averaged over the windows that have a teacher only.
  World<double> w(1.0, 1.3);
  std::vector<Sample<double>> batch{w.sample(rng, 1, 3), w.sample(rng, 2, 3)};
  PreparedBatch<double> prepared;
  prepare_batch(batch, make_dmi_layout(w.sensors_source.coords), prepared);
  const Td q_pred = ag::concat<double>({batch[0].q_source, batch[1].q_source}, 0);
  LossWeights weights;
  weights.distill = 10;
  const LossTerms<double> none = prediction_loss<double>(q_pred, prepared, batch, nullptr, weights);
  CHECK(none.distill.item() == 0);
  batch[1].q_teacher = batch[1].q_source;
  const LossTerms<double> same = prediction_loss<double>(q_pred, prepared, batch, nullptr, weights);
  CHECK(same.distill.item() == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(same.total.item() == doctest::Approx(none.total.item()));
  batch[1].q_teacher = ag::add_scalar(batch[1].q_source, 0.1);
  const LossTerms<double> off = prediction_loss<double>(q_pred, prepared, batch, nullptr, weights);
  CHECK(off.distill.item() > 0.01 - 1e-12);  // at least the rotations' 0.1^2
  CHECK(off.total.item() == doctest::Approx(none.total.item() + 10 * off.distill.item()));
  batch[1].q_teacher = Td::zeros({1, 3, 22, 6});
  CHECK_THROWS_WITH_AS(prediction_loss<double>(q_pred, prepared, batch, nullptr, weights),
                       doctest::Contains("a teacher of shape"), ag::Error);
}
