// Micro-benchmark of autograd/ (float): GEMM throughput of the matmul op against raw Eigen, and
// the per-op overhead of a chain of small element-wise ops (forward + backward) against the same
// arithmetic written as a plain loop. Prints a table of medians; asserts nothing.
//
//   bench_autograd [--repeats N]
#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "cli/args.h"
#include "autograd/ops.h"
#include "bench/timing.h"

using namespace ag;
using Clock = std::chrono::steady_clock;

namespace {

using bench::cpu_model;
using bench::median_seconds;

}  // namespace

int run(int argc, char** argv) {
  const meshret::cli::Args args(argc, argv, 1, {"repeats"}, {});
  if (args.help()) {
    std::printf("bench_autograd [--repeats N]: matmul GFLOP/s (autograd op vs raw Eigen) and per-op overhead\n");
    return 0;
  }
  const int repeats = int(args.integer_in("repeats", 9, 1, 1000000));
  const int threads = omp_get_max_threads();
  std::printf("machine: %s, %d OpenMP threads; medians of %d runs\n\n", cpu_model().c_str(), threads, repeats);

  // ---- 512 x 512 x 512 matmul ----
  const int n = 512;
  const double flops = 2.0 * n * n * n;
  Rng rng(1);
  Tensor<float> a = Tensor<float>::randn({n, n}, rng), b = Tensor<float>::randn({n, n}, rng);
  Eigen::MatrixXf ea = Eigen::MatrixXf::Random(n, n), eb = Eigen::MatrixXf::Random(n, n), ec(n, n);
  const double t_eigen = median_seconds(repeats, [&] { ec.noalias() = ea * eb; });
  auto op_time = [&](int nthreads, bool with_backward) {
    omp_set_num_threads(nthreads);
    Tensor<float> wa = a.detach(), wb = b.detach();
    if (with_backward) wa.set_requires_grad(), wb.set_requires_grad();
    Tensor<float> upstream = Tensor<float>::ones({n, n});
    double t = median_seconds(repeats, [&] {
      Tensor<float> c = matmul(wa, wb);
      if (with_backward) c.backward(upstream);
    });
    omp_set_num_threads(threads);
    return t;
  };
  const double t_op1 = op_time(1, false), t_opn = op_time(threads, false);
  const double t_fb1 = op_time(1, true), t_fbn = op_time(threads, true);
  std::printf("%-44s %10s %10s %12s\n", "matmul 512x512x512 (float)", "ms", "GFLOP/s", "vs Eigen 1t");
  auto row = [&](const char* name, double t, double work) {
    std::printf("%-44s %10.2f %10.1f %12.2f\n", name, t * 1e3, work / t * 1e-9, (work / t) / (flops / t_eigen));
  };
  row("raw Eigen product, 1 thread", t_eigen, flops);
  row("autograd matmul forward, 1 thread", t_op1, flops);
  char label[64];
  std::snprintf(label, sizeof label, "autograd matmul forward, %d threads", threads);
  row(label, t_opn, flops);
  row("autograd matmul forward+backward, 1 thread", t_fb1, 3 * flops);
  std::snprintf(label, sizeof label, "autograd matmul forward+backward, %d threads", threads);
  row(label, t_fbn, 3 * flops);

  // ---- per-op overhead: y = sum(sigmoid(tanh(x * 1.5 + 0.1) * x - x)) on small tensors ----
  std::printf("\n%-44s %10s %10s %12s\n", "element-wise chain, fwd+bwd, 7 ops", "us/chain", "us/op", "vs loop");
  for (int size : {16, 1024, 65536}) {
    Tensor<float> x = Tensor<float>::randn({size}, rng);
    x.set_requires_grad();
    const int inner = std::max(1, 200000 / size);
    const double t_chain =
        median_seconds(repeats,
                       [&] {
                         for (int k = 0; k < inner; ++k) {
                           Tensor<float> y = sum(sigmoid(sub(mul(tanh(add_scalar(mul_scalar(x, 1.5f), 0.1f)), x), x)));
                           y.backward();
                         }
                       }) /
        inner;
    // The same forward and backward arithmetic as a plain loop (the reference).
    std::vector<float> xs(x.data(), x.data() + size), gx(size);
    float sink = 0;
    const double t_loop = median_seconds(repeats,
                                         [&] {
                                           for (int k = 0; k < inner; ++k) {
                                             float total = 0;
                                             for (int i = 0; i < size; ++i) {
                                               const float u = std::tanh(1.5f * xs[i] + 0.1f), v = u * xs[i] - xs[i],
                                                           s = 1 / (1 + std::exp(-v));
                                               total += s;
                                               const float dv = s * (1 - s), du = dv * xs[i];
                                               gx[i] += du * (1 - u * u) * 1.5f + dv * (u - 1);
                                             }
                                             sink += total;
                                           }
                                         }) /
                          inner;
    std::snprintf(label, sizeof label, "size %d", size);
    std::printf("%-44s %10.2f %10.2f %12.1f\n", label, t_chain * 1e6, t_chain * 1e6 / 7, t_chain / t_loop);
    if (sink == 12345.f) std::printf(" ");
  }
  return 0;
}

int main(int argc, char** argv) {
  return meshret::cli::run_tool("bench_autograd", [&] { return run(argc, argv); });
}
