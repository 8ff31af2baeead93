// Benchmark of nn/ (float) at MeshRet's paper sizes, the counterpart of bench_nn_torch.py (same
// shapes in PyTorch; bench/run_nn_bench.sh runs both and prints the ratio):
//   - PointNet encoder: 60 points per set, input width 23, width 256, six layers, over
//     B x 30 frames x 48 sensors point sets (input [B, 30, 48, 60, 23], B = 16 in the paper);
//   - the released code's block PointNet (nn/block_pointnet.h, one fused op) as the `paper`
//     preset's DMI encoder runs it per interaction group and window: the per-sensor net over
//     [30 frames, 48 sensors, 20 pairs, 24 features] (widths 8, 8, 8, 16; its forward computed
//     again in the backward) and the per-frame net over [30, 48, 16] (widths 32 to 256);
//   - TransformerEncoder and TransformerDecoder, 8 layers each: d 256, 4 heads, ff 256,
//     batch 16, sequence 31 (the geometry token and 30 frames), dropout 0; the decoder reads a
//     memory of the same length under the alignment mask.
// Each model is timed in inference (eval mode, no gradient recording) and in training
// (forward + backward from a fixed upstream gradient into the parameters; the inputs take no
// gradient). Prints ms per call (median of --repeats runs after one warm-up) and GFLOP/s, the
// flops being those of the matrix products only (2 M N K each; backward counted as twice the
// forward), and how many buffers one more call had to take from the system instead of autograd's
// pool. Asserts nothing.
//
//   bench_nn [--repeats N] [--pointnet-batch B] [--only pointnet|block|encoder|decoder] [--tsv]
//
// Legend: B batch, L sequence length, d model width, H heads, F feed-forward width.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "cli/args.h"
#include "bench/timing.h"
#include "nn/block_pointnet.h"
#include "nn/mlp.h"
#include "nn/transformer.h"

using ag::Tensor;
using Clock = std::chrono::steady_clock;

namespace {

using bench::cpu_model;
using bench::median_seconds;

// Forward matmul flops. PointNet: every point goes through I x D, then (depth - 1) D x D.
double pointnet_flops(double points, double in, double width, int depth) {
  return 2 * points * (in * width + (depth - 1) * width * width);
}
// Block PointNet: per point each block's three layers (in x w, w x w, w x w) and, but in the
// last block, its mix (2w x 2w); per set the output layer.
double block_pointnet_flops(double points, double sets, double in, const std::vector<int64_t>& widths, double out) {
  double per_point = 0;
  for (size_t k = 0; k < widths.size(); ++k) {
    const double w = double(widths[k]);
    per_point += in * w + 2 * w * w + (k + 1 < widths.size() ? 4 * w * w : 0);
    in = 2 * w;
  }
  return 2 * (points * per_point + sets * double(widths.back()) * out);
}

// Multi-head attention with Lq queries and Lk keys: the q, k, v and output projections, the
// scores Q K^T and the weighted sum of values (over all heads: 2 Lq Lk d each).
double attention_flops(double B, double Lq, double Lk, double d) {
  return 2 * B * (Lq * d * d + 2 * Lk * d * d + Lq * d * d) + 2 * (2 * B * Lq * Lk * d);
}
double feed_forward_flops(double B, double L, double d, double F) { return 2 * (2 * B * L * d * F); }

struct Row {
  std::string model, pass;
  double seconds, flops;
  size_t system_allocations;  // buffers one more call had to take from the system, not the pool
};

class Table {
 public:
  explicit Table(bool tsv) : tsv_(tsv) {
    if (!tsv_) std::printf("%-40s %-22s %10s %10s %14s\n", "model", "pass", "ms/call", "GFLOP/s", "new buffers");
  }
  void add(const Row& r) {
    if (tsv_)
      std::printf("%s\t%s\t%.3f\t%.2f\t%zu\n", r.model.c_str(), r.pass.c_str(), r.seconds * 1e3,
                  r.flops / r.seconds * 1e-9, r.system_allocations);
    else
      std::printf("%-40s %-22s %10.2f %10.1f %14zu\n", r.model.c_str(), r.pass.c_str(), r.seconds * 1e3,
                  r.flops / r.seconds * 1e-9, r.system_allocations);
    std::fflush(stdout);
  }

 private:
  bool tsv_;
};

// Buffers that one call of f takes from the system rather than from autograd's pool (after the
// timed runs, so the pool is as warm as it gets): nonzero means page faults every call.
size_t system_allocations_per_call(const std::function<void()>& f) {
  const size_t before = ag::pool::stats().system_allocations;
  f();
  return ag::pool::stats().system_allocations - before;
}

// Times `forward` in inference and forward + backward in training on `module`.
template <typename M>
void time_model(Table& table, const std::string& name, M& module, const std::function<Tensor<float>()>& forward,
                double forward_flops, int repeats) {
  module.eval();
  auto infer = [&] {
    ag::NoGradGuard no_grad;
    Tensor<float> out = forward();
  };
  const double t_infer = median_seconds(repeats, infer);
  table.add({name, "forward (inference)", t_infer, forward_flops, system_allocations_per_call(infer)});

  module.train();  // dropout is 0, so train mode only matters for recording
  Tensor<float> upstream;
  {
    ag::NoGradGuard no_grad;
    ag::Rng rng(7);
    upstream = Tensor<float>::randn(forward().shape(), rng);
  }
  auto train = [&] {
    module.zero_grad();
    Tensor<float> out = forward();
    out.backward(upstream);
  };
  const double t_train = median_seconds(repeats, train);
  table.add({name, "forward+backward", t_train, 3 * forward_flops, system_allocations_per_call(train)});
}

}  // namespace

int run(int argc, char** argv) {
  const meshret::cli::Args args(argc, argv, 1, {"repeats", "pointnet-batch", "only"}, {"tsv"});
  if (args.help()) {
    std::printf(
        "bench_nn [--repeats N] [--pointnet-batch B] [--only pointnet|block|encoder|decoder] [--tsv]\n"
        "  times nn/ PointNet ([B, 30, 48, 60, 23], width 256, 6 layers; B = 16 by default), the block\n"
        "  PointNets of the paper preset's DMI encoder (one group, one window) and 8-layer\n"
        "  TransformerEncoder / TransformerDecoder (d 256, 4 heads, ff 256, batch 16, length 31)\n");
    return 0;
  }
  const int repeats = int(args.integer_in("repeats", 5, 1, 1000000));
  const int64_t pointnet_batch = args.integer_in("pointnet-batch", 16, 1, 1000000);
  const std::string only = args.get("only");
  const bool tsv = args.has("tsv");
  std::printf("%smachine: %s, %d OpenMP threads; medians of %d runs after a warm-up\n", tsv ? "# " : "",
              cpu_model().c_str(), omp_get_max_threads(), repeats);
  Table table(tsv);
  ag::Rng rng(1);

  if (!only.empty() && only != "pointnet" && only != "block" && only != "encoder" && only != "decoder")
    meshret::cli::usage_fail("--only ", only, ": expected pointnet, block, encoder or decoder");
  if (only.empty() || only == "pointnet") {
    const int64_t frames = 30, sensors = 48, points = 60, in = 23, width = 256;
    const int depth = 6;
    nn::PointNet<float> pointnet(in, width, depth, rng);
    const Tensor<float> x = Tensor<float>::randn({pointnet_batch, frames, sensors, points, in}, rng);
    const double flops = pointnet_flops(double(x.numel() / in), in, width, depth);
    char name[96];
    std::snprintf(name, sizeof name, "PointNet [%lld,30,48,60,23] w256 x6", (long long)pointnet_batch);
    time_model(table, name, pointnet, [&] { return pointnet.forward(x); }, flops, repeats);
  }

  if (only.empty() || only == "block") {
    const int64_t frames = 30, sensors = 48, pairs = 20, features = 24;
    const std::vector<int64_t> sensor_widths{8, 8, 8, 16}, frame_widths{32, 64, 128, 256};
    nn::BlockPointNet<float> per_sensor(features, sensor_widths, 16, rng, {.recompute = true});
    nn::BlockPointNet<float> per_frame(16, frame_widths, 256, rng);
    const Tensor<float> pairs_in = Tensor<float>::randn({frames, sensors, pairs, features}, rng);
    const Tensor<float> sensors_in = Tensor<float>::randn({frames, sensors, 16}, rng);
    time_model(table, "BlockPointNet per-sensor [30,48,20,24]", per_sensor,
               [&] { return per_sensor.forward(pairs_in); },
               block_pointnet_flops(frames * sensors * pairs, frames * sensors, features, sensor_widths, 16), repeats);
    time_model(table, "BlockPointNet per-frame [30,48,16]", per_frame, [&] { return per_frame.forward(sensors_in); },
               block_pointnet_flops(frames * sensors, frames, 16, frame_widths, 256), repeats);
  }

  const int64_t B = 16, L = 31, layers = 8;
  nn::TransformerConfig c;
  c.d = 256, c.heads = 4, c.ff = 256, c.dropout = 0;
  if (only.empty() || only == "encoder") {
    nn::TransformerEncoder<float> encoder(c, layers, rng);
    const Tensor<float> x = Tensor<float>::randn({B, L, c.d}, rng);
    const double flops = layers * (attention_flops(B, L, L, c.d) + feed_forward_flops(B, L, c.d, c.ff));
    time_model(table, "TransformerEncoder 8L d256 [16,31]", encoder, [&] { return encoder.forward(x); }, flops,
               repeats);
  }
  if (only.empty() || only == "decoder") {
    nn::TransformerDecoder<float> decoder(c, layers, rng);
    const Tensor<float> x = Tensor<float>::randn({B, L, c.d}, rng);
    const Tensor<float> memory = Tensor<float>::randn({B, L, c.d}, rng);
    const ag::Mask alignment = nn::alignment_mask(L, 1);
    nn::AttentionMasks memory_masks;
    memory_masks.attn_mask = &alignment;
    const double flops =
        layers * (2 * attention_flops(B, L, L, c.d) + feed_forward_flops(B, L, c.d, c.ff));
    time_model(table, "TransformerDecoder 8L d256 [16,31]", decoder,
               [&] { return decoder.forward(x, memory, {}, memory_masks); }, flops, repeats);
  }
  return 0;
}

int main(int argc, char** argv) {
  return meshret::cli::run_tool("bench_nn", [&] { return run(argc, argv); });
}
