// Benchmark of meshret/ on this machine: sensor derivation per character, DMI field extraction
// (288 sensors, L = 20), forward and forward+backward of a training step per preset, and the
// penetration metric. Prints a table of medians; asserts nothing.
//
//   bench_meshret [--repeats N] [--presets tiny,small,paper]
//   bench_meshret --shapes PRESET                  the network's shapes as JSON, for bench/meshret_torch.py
//   bench_meshret --network PRESET [--batch B]
//                                                  the network alone on random inputs of those shapes:
//                                                  forward and training step (forward, mean of the
//                                                  squared output, backward) times and peak memory,
//                                                  as bench/meshret_torch.py times its twin
//   bench_meshret --parity PRESET DIR              the network in double on random inputs with holes in
//                                                  every mask: its weights, inputs, outputs and gradients
//                                                  for bench/meshret_torch.py --parity DIR
//   --set "key=value ..."                          with any of these: ModelConfig::describe()'s keys
//                                                  changed from the preset's
//
// bench/run_meshret_bench.sh runs --shapes and --network against PyTorch and prints one table;
// bench/check_torch_twin.sh (a ctest) runs --parity.
#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>

#include "cli/args.h"
#include "bench/timing.h"
#include "geometry/forward_kinematics.h"
#include "formats/npz.h"
#include "meshret/losses.h"
#include "meshret/metrics.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;
using Clock = std::chrono::steady_clock;

using bench::median_seconds;

namespace {
geo::Character character(double girth) {
  geo::Character c = geo_test::synth_character(girth);
  geo::finalize_character(c);
  return c;
}

Tensor<float> random_rotations(ag::Rng& rng, int64_t B, int64_t T) {
  Tensor<float> q = Tensor<float>::zeros({B, T, kJoints, 6});
  for (int64_t i = 0; i < B * T * kJoints; ++i) {
    q.data()[i * 6] = 1, q.data()[i * 6 + 4] = 1;
    for (int k = 0; k < 6; ++k) q.data()[i * 6 + k] += float(0.2 * rng.normal());
  }
  return q;
}
std::string json_list(const std::vector<int64_t>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + "]";
}

// A preset with "key=value ..." (ModelConfig::describe()'s keys) changed.
ModelConfig config_of(const std::string& preset, const std::string& changes) {
  const ModelConfig c = ModelConfig::from_preset(preset);
  return changes.empty() ? c : ModelConfig::from_description(c.describe() + " " + changes);
}

// The network's shapes, for its PyTorch twin. The regions follow region_sensors()'s order.
void print_shapes(const ModelConfig& c, FILE* out) {
  ag::Rng rng(1);
  MeshRetModel<float> model(c, default_sensor_coords(), rng);
  std::fprintf(out, "{\"preset\": \"%s\", \"d_model\": %d, \"heads\": %d, \"ff\": %d, \"activation\": \"%s\", "
               "\"dropout\": %g, \"encoder_layers\": %d, \"decoder_layers\": %d, \"window\": %d, "
               "\"bone_embedding\": %d, \"pair_features\": %d, \"geometry_features\": %d, \"head\": \"%s\", "
               "\"parameters\": %lld,\n",
               c.preset.c_str(), c.d_model, c.heads, c.ff, c.activation.c_str(), c.dropout, c.encoder_layers,
               c.decoder_layers, c.window, c.bone_embedding, kPairFeatures, kGeometryFeatures, c.head.c_str(),
               (long long)model.parameter_count());
  std::fprintf(out, " \"dmi_sensor_widths\": %s, \"dmi_frame_widths\": %s, \"geometry_widths\": %s,\n",
               json_list(c.dmi_sensor_widths).c_str(), json_list(c.dmi_frame_widths).c_str(),
               json_list(c.geometry_widths).c_str());
  std::fprintf(out, " \"groups\": [");
  for (int g = 0; g < kGroups; ++g)
    std::fprintf(out, "%s{\"name\": \"%s\", \"K\": %zu, \"P\": %lld}", g ? ", " : "",
                 interaction_groups()[g].name.c_str(), model.layout().observers[g].size(),
                 (long long)model.layout().pairs_per_observer(g));
  std::fprintf(out, "],\n \"regions\": [");
  for (int r = 0; r < 4; ++r) std::fprintf(out, "%s%zu", r ? ", " : "", model.region_sensors()[r].size());
  std::fprintf(out, "],\n \"extra_inputs\": %s, \"end_effector_sensors\": %lld,\n", c.extra_inputs ? "true" : "false",
               (long long)model.end_effector_sensor_count());
  std::fprintf(out, " \"as_released\": %s, \"embedding_rows\": %d, \"sensor_coordinates\": %d, \"place_features\": %d}\n",
               c.as_released ? "true" : "false", c.as_released ? geo::kBodyParts : kJoints,
               model.sensor_coordinate_width(), kGeometryPlaceFeatures);
}

// Random inputs of the network's real shapes for B windows of S sensors: pair sensors drawn
// uniformly, the rest standard normal; `pairs` must outlive `in`. Without holes every pair and
// sensor is valid. With them the masks have holes of every kind the pools meet: about a fifth of
// the pairs and a tenth of the observation sensors (all their pairs) are invalid, group g has no
// valid pair in frame g, about a tenth of the geometry sensors are invalid, and so is the last
// window's whole source head region.
template <typename T>
void random_input(MeshRetModel<T>& model, int64_t S, int64_t B, ag::Rng& rng, bool holes, DmiPairs& pairs,
                  ModelInput<T>& in) {
  const int64_t frames = model.config().window, N = B * frames;
  const auto random = [&](const ag::Shape& shape) {
    Tensor<T> t = Tensor<T>::empty(shape);
    for (int64_t i = 0; i < t.numel(); ++i) t.data()[i] = T(rng.normal());
    return t;
  };
  for (int g = 0; g < kGroups; ++g) {
    GroupPairs& p = pairs.groups[g];
    p.N = N, p.K = int64_t(model.layout().observers[g].size()), p.P = model.layout().pairs_per_observer(g);
    const int64_t n = p.N * p.K * p.P;
    p.i.clear(), p.j.clear();
    for (int64_t q = 0; q < n; ++q) p.i.push_back(int64_t(rng.below(uint64_t(S)))), p.j.push_back(int64_t(rng.below(uint64_t(S))));
    p.valid.assign(n, 1);
    in.d_source[g] = random({p.N, p.K, p.P, kPairFeatures});
  }
  in.pairs = &pairs;
  in.q_source = random({B, frames, kJoints, 6});
  in.geometry_source = random({B, S, kGeometryFeatures});
  in.geometry_target = random({B, S, kGeometryFeatures});
  in.valid_source = in.valid_target = ag::Mask(ag::Shape{B, S}, std::vector<uint8_t>(B * S, 1));
  in.ee_velocity_source = random({B, frames, model.end_effector_sensor_count(), 3});
  if (!holes) return;
  for (int g = 0; g < kGroups; ++g) {
    GroupPairs& p = pairs.groups[g];
    for (int64_t o = 0; o < p.N * p.K; ++o) {  // observation sensor o % K of frame o / K
      const bool observer = o / p.K != g && rng.uniform() >= 0.1;
      for (int64_t q = o * p.P; q < (o + 1) * p.P; ++q) p.valid[q] = observer && rng.uniform() >= 0.2;
    }
  }
  for (ag::Mask* m : {&in.valid_source, &in.valid_target})
    for (uint8_t& v : m->values) v = rng.uniform() >= 0.1;
  for (int64_t s : model.region_sensors()[1]) in.valid_source.values[(B - 1) * S + s] = 0;
}

// The network in double on random inputs with holes, for bench/meshret_torch.py --parity DIR:
// DIR/shapes.json (print_shapes) and DIR/parity.npz, every number a float64:
//   parity_version                 2
//   param.NAME, grad.NAME          each parameter of named_parameters() and the gradient of the loss
//   input.q_source [B, T, J, 6], input.geometry_source|target [B, S, 14], input.valid_source|target
//   [B, S], input.ee_velocity_source [B, T, E, 3], input.GROUP.d [N, K, P, 4] and input.GROUP.i|j|valid
//   [N, K, P]: what forward() takes (pair sensor indices, not the bones and coordinates it gathers)
//   sensor.embedding [S], sensor.coords [S, C]  each sensor's embedding row and coordinates as the
//                                  network reads them (MeshRetModel::embedding_rows, sensor_coordinates)
//   region.R [S_r]                 region_sensors()[R]
//   output.eval                    forward() in eval mode [B, T, J, 6]
//   output.train, loss             forward() in train mode and mean(output.train^2), backward from it
// Needs dropout 0: the twin cannot draw the same dropout masks.
int write_parity(const ModelConfig& c, const std::string& dir) {
  if (c.dropout != 0) {
    std::fprintf(stderr,
                 "bench_meshret --parity: dropout %g; the twin cannot draw the same dropout masks "
                 "(give --set dropout=0)\n",
                 c.dropout);
    return 2;
  }
  const std::vector<SensorCoord> coords = default_sensor_coords();
  ag::Rng rng(1);
  MeshRetModel<double> model(c, coords, rng);
  DmiPairs pairs;
  ModelInput<double> in;
  random_input(model, int64_t(coords.size()), 2, rng, true, pairs, in);

  std::map<std::string, geo::NpyArray> out;
  const auto put = [&](const std::string& name, const ag::Shape& shape, std::vector<double> numbers) {
    geo::NpyArray a;
    a.dtype = "<f8", a.shape = shape.dims(), a.numbers = std::move(numbers);
    AG_CHECK(a.size() == int64_t(a.numbers.size()), "write_parity: ", name, " of shape ", shape, " holds ",
             a.numbers.size(), " numbers");
    out[name] = std::move(a);
  };
  const auto put_tensor = [&](const std::string& name, const Tensor<double>& t) {
    put(name, t.shape(), t.to_vector());
  };
  const auto put_ints = [&](const std::string& name, const ag::Shape& shape, const auto& values) {
    put(name, shape, std::vector<double>(values.begin(), values.end()));
  };
  put("parity_version", ag::Shape{}, {2});
  model.eval();
  {
    ag::NoGradGuard no_grad;
    put_tensor("output.eval", model.forward(in));
  }
  model.train();
  model.zero_grad();
  const Tensor<double> q = model.forward(in);
  Tensor<double> loss = ag::mean(ag::mul(q, q));
  loss.backward();
  put_tensor("output.train", q);
  put_tensor("loss", loss);
  for (const auto& [name, p] : model.named_parameters())
    put_tensor("param." + name, *p), put_tensor("grad." + name, p->grad());

  put_tensor("input.q_source", in.q_source);
  put_tensor("input.geometry_source", in.geometry_source);
  put_tensor("input.geometry_target", in.geometry_target);
  put_ints("input.valid_source", in.valid_source.shape, in.valid_source.values);
  put_ints("input.valid_target", in.valid_target.shape, in.valid_target.values);
  put_tensor("input.ee_velocity_source", in.ee_velocity_source);
  for (int g = 0; g < kGroups; ++g) {
    const GroupPairs& p = pairs.groups[g];
    const std::string name = "input." + interaction_groups()[g].name;
    const ag::Shape shape{p.N, p.K, p.P};
    put_tensor(name + ".d", in.d_source[g]);
    put_ints(name + ".i", shape, p.i);
    put_ints(name + ".j", shape, p.j);
    put_ints(name + ".valid", shape, p.valid);
  }
  const int64_t S = int64_t(coords.size());
  put_ints("sensor.embedding", ag::Shape{S}, model.embedding_rows());
  put("sensor.coords", ag::Shape{S, model.sensor_coordinate_width()}, model.sensor_coordinates());
  for (int r = 0; r < 4; ++r)
    put_ints("region." + std::to_string(r), ag::Shape{int64_t(model.region_sensors()[r].size())},
             model.region_sensors()[r]);

  std::filesystem::create_directories(dir);
  const std::string error = geo::write_npz(dir + "/parity.npz", out, false);
  if (!error.empty()) return std::fprintf(stderr, "bench_meshret --parity: %s\n", error.c_str()), 1;
  FILE* shapes = std::fopen((dir + "/shapes.json").c_str(), "w");
  if (!shapes) return std::fprintf(stderr, "bench_meshret --parity: cannot write %s/shapes.json\n", dir.c_str()), 1;
  print_shapes(c, shapes);
  std::fclose(shapes);
  std::printf("parity: %s, %zu arrays in %s/parity.npz, loss %.6f\n", c.describe().c_str(), out.size(), dir.c_str(),
              loss.data()[0]);
  return 0;
}

// The network alone on random inputs of its real shapes (all pairs and sensors valid).
void time_network(const ModelConfig& c, int64_t B, int repeats) {
  const std::vector<SensorCoord> coords = default_sensor_coords();
  ag::Rng rng(1);
  MeshRetModel<float> model(c, coords, rng);
  DmiPairs pairs;
  ModelInput<float> in;
  random_input(model, int64_t(coords.size()), B, rng, false, pairs, in);
  std::printf("# meshret %d OpenMP threads, parameters %lld\n", omp_get_max_threads(), (long long)model.parameter_count());
  model.eval();
  const double t_fwd = median_seconds(
      repeats,
      [&] {
        ag::NoGradGuard no_grad;
        model.forward(in);
      },
      1);
  std::printf("meshret forward_ms %.1f\n", t_fwd * 1e3);
  std::fflush(stdout);
  model.train();
  const double t_step = median_seconds(
      repeats,
      [&] {
        model.zero_grad();
        const Tensor<float> out = model.forward(in);
        ag::mean(ag::mul(out, out)).backward();
      },
      1);
  std::printf("meshret train_step_ms %.1f\n", t_step * 1e3);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("meshret peak_rss_mb %.0f\n", double(usage.ru_maxrss) / 1024);
  const ag::pool::Stats pool = ag::pool::stats();
  std::printf("# tensor pool: peak live %.0f MB, peak held (live + cached) %.0f MB\n", double(pool.peak_live_bytes) / 1e6,
              double(pool.peak_held_bytes) / 1e6);
}

}  // namespace

int run(int argc, char** argv) {
  // --parity PRESET DIR: the folder is the one argument besides the flags.
  const meshret::cli::Args args(argc, argv, 1, {"repeats", "presets", "shapes", "network", "batch", "parity", "set"}, {}, 1);
  if (args.help()) {
    std::printf("bench_meshret [--repeats N] [--presets tiny,small,paper] | --shapes PRESET | --network PRESET "
                "[--batch B] [--repeats N] | --parity PRESET DIR; --set \"key=value ...\"\n");
    return 0;
  }
  const int repeats = int(args.integer_in("repeats", 3, 1, 1000000));
  const int64_t batch = args.integer_in("batch", 1, 1, 1000000);
  const std::string presets = args.get("presets", "tiny,small,paper"), shapes = args.get("shapes"),
                    network = args.get("network"), parity = args.get("parity"), changes = args.get("set");
  if (!parity.empty() && args.positional().empty()) meshret::cli::usage_fail("--parity PRESET DIR needs the folder DIR");
  if (parity.empty() && !args.positional().empty())
    meshret::cli::usage_fail("unexpected argument '", args.positional()[0], "' (only --parity takes a folder)");
  const std::string parity_dir = parity.empty() ? "" : args.positional()[0];
  if (!shapes.empty()) return print_shapes(config_of(shapes, changes), stdout), 0;
  if (!network.empty()) return time_network(config_of(network, changes), batch, repeats), 0;
  if (!parity.empty()) return write_parity(config_of(parity, changes), parity_dir);
  std::printf("%d OpenMP threads, medians of %d runs; the synthetic tube character (%s)\n\n", omp_get_max_threads(),
              repeats, "tests/geometry/synth_character.h");
  const geo::Character a = character(1.0), b = character(1.6);
  std::printf("%-52s %12s\n", "what", "time");
  SensorSet sa, sb;
  const double t_sensors = median_seconds(repeats, [&] { sa = derive_sensors(a); });
  sb = derive_sensors(b);
  const std::string what = "sensor derivation, " + std::to_string(sa.size()) + " sensors, one character";
  std::printf("%-52s %9.2f ms  (%d triangles)\n", what.c_str(), t_sensors * 1e3, a.face_count());

  const Rig<float> ra = make_rig<float>(a, sa), rb = make_rig<float>(b, sb);
  ag::Rng rng(1);
  const int64_t frames = 120;
  const Tensor<float> q = random_rotations(rng, 1, frames);
  Tensor<float> root = Tensor<float>::zeros({frames, 3});
  const DmiLayout layout = make_dmi_layout(sa.coords, 20);
  const double t_dmi = median_seconds(repeats, [&] {
    ag::NoGradGuard no_grad;
    const PosedSensors<float> p = pose_sensors(ra, pose_skeleton(ra, rot6d_to_matrix(ag::reshape(q, {frames, kJoints, 6})), root));
    const DmiPairs pairs = select_pairs(p.p, sa.valid, layout);
    for (int g = 0; g < kGroups; ++g) pair_vectors(p, pairs.groups[g]);
  });
  std::printf("%-52s %9.0f frames/s\n", "DMI field extraction (pose, select, vectors), L = 20", frames / t_dmi);

  Eigen::MatrixX4d Q = geo::identity_rotations(30, kJoints);
  Eigen::MatrixX3d R = a.rest_joints.row(0).replicate(30, 1);
  const double t_pen = median_seconds(repeats, [&] { penetration_percent(a, Q, R); });
  std::printf("%-52s %9.0f frames/s  (%d vertices)\n", "penetration metric", 30 / t_pen, a.vertex_count());

  std::printf("\n%-8s %6s %6s %12s %14s %18s\n", "preset", "batch", "frames", "parameters", "forward ms", "forward+backward ms");
  std::stringstream list(presets);
  std::string name;
  while (std::getline(list, name, ',')) {
    const ModelConfig config = ModelConfig::from_preset(name);
    // Small batches keep the table quick; the whole network against PyTorch is --network (and
    // bench/run_meshret_bench.sh).
    const int64_t B = name == "paper" ? 1 : (name == "small" ? 4 : 8), T = config.window;
    ag::Rng mrng(2);
    MeshRetModel<float> model(config, sa.coords, mrng);
    nn::TemporalDiscriminator<float> disc(kJoints * 6, config.discriminator_channels, mrng);
    Sample<float> s;
    s.source = &a, s.target = &b, s.rig_source = &ra, s.rig_target = &rb;
    s.geometry_source = geometry_features<float>(a, sa);
    s.geometry_target = geometry_features<float>(b, sb);
    s.q_source = random_rotations(mrng, B, T);
    s.root_source = Tensor<float>::zeros({B, T, 3});
    const std::vector<Sample<float>> batch{s};  // B windows of one pair (no per-sample kinematics to time)
    const int reps = name == "paper" ? 1 : repeats;
    const int warmups = name == "paper" ? 0 : 1;  // a paper step takes minutes
    const double t_fwd = median_seconds(
        reps,
        [&] {
          ag::NoGradGuard no_grad;
          generator_loss(model, &disc, batch);
        },
        warmups);
    const double t_fb = median_seconds(
        reps,
        [&] {
          LossTerms<float> terms = generator_loss(model, &disc, batch);
          terms.total.backward();
          model.zero_grad();
          disc.zero_grad();
        },
        warmups);
    std::printf("%-8s %6lld %6lld %12lld %14.1f %18.1f\n", name.c_str(), (long long)B, (long long)T,
                (long long)model.parameter_count(), t_fwd * 1e3, t_fb * 1e3);
  }
  return 0;
}

int main(int argc, char** argv) {
  return meshret::cli::run_tool("bench_meshret", [&] { return run(argc, argv); });
}
