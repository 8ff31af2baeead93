// How far apart two checkpoints' float tensors (those whose names start with PREFIX, default
// "model.") are: over all of them together, |a - b| / |a| (Euclidean norms), which must be at most
// TOL (default 1e-6: exit 0, else 1, and 1 when the two do not hold the same tensors); also the
// tensor with the largest max |a - b| / max |a|, for the reader. The per-tensor figure is not the
// test: a tensor that starts at zero and gets no gradient in exact arithmetic (an attention key
// bias, to which the softmax is blind) stays at rounding noise, which Adam divides by its own
// size.
// The data-parallel test (tests/train/mpi_parity.sh) compares N ranks with one process with it.
//
// With --from A0.ckpt (where both runs started), the norm is of the distance trained instead,
// |a - b| / |a - a0|: the stricter measure, since the initial weights dominate |a| early on.
//
//   checkpoint_diff A.ckpt B.ckpt [--prefix model.] [--tol 1e-6] [--from A0.ckpt]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/args.h"
#include "nn/checkpoint.h"

int main(int argc, char** argv) {
  const char* usage = "usage: checkpoint_diff A.ckpt B.ckpt [--prefix model.] [--tol 1e-6]\n";
  return meshret::cli::run_tool("checkpoint_diff", [&] {
    const meshret::cli::Args args(argc, argv, 1, {"prefix", "tol", "from"}, {}, 2);
    if (args.help()) return std::printf("%s", usage), 0;
    if (args.positional().size() != 2) return std::fprintf(stderr, "%s", usage), 2;
    const std::string& a_file = args.positional()[0];
    const std::string& b_file = args.positional()[1];
    const std::string prefix = args.get("prefix", "model."), from = args.get("from");
    const double tol = args.number("tol", 1e-6);
    const nn::Checkpoint a = nn::load_checkpoint(a_file), b = nn::load_checkpoint(b_file);
    const nn::Checkpoint start = from.empty() ? nn::Checkpoint{} : nn::load_checkpoint(from);
    double worst = 0, identical = 1, diff2 = 0, norm2 = 0;
    std::string worst_name;
    int compared = 0;
    for (const nn::StoredTensor& t : a.tensors()) {
      if (t.name.rfind(prefix, 0) != 0 || t.dtype != nn::DType::f32) continue;
      if (!b.has(t.name)) return std::fprintf(stderr, "checkpoint_diff: %s has no %s\n", b_file.c_str(), t.name.c_str()), 1;
      const std::vector<float> x = a.tensor<float>(t.name).to_vector(), y = b.tensor<float>(t.name, t.shape).to_vector();
      const std::vector<float> x0 =
          from.empty() ? std::vector<float>(x.size(), 0.0f) : start.tensor<float>(t.name, t.shape).to_vector();
      double scale = 0, apart = 0;
      for (size_t k = 0; k < x.size(); ++k) {
        scale = std::max(scale, double(std::abs(x[k])));
        apart = std::max(apart, double(std::abs(x[k] - y[k])));
        identical = identical && x[k] == y[k];
        diff2 += double(x[k] - y[k]) * double(x[k] - y[k]);
        norm2 += double(x[k] - x0[k]) * double(x[k] - x0[k]);
      }
      const double relative = apart / std::max(scale, 1e-30);
      if (relative >= worst) worst = relative, worst_name = t.name;
      ++compared;
    }
    if (compared == 0) return std::fprintf(stderr, "checkpoint_diff: no float tensor named %s*\n", prefix.c_str()), 1;
    const double overall = std::sqrt(diff2 / std::max(norm2, 1e-300));
    std::printf("%d tensors %s*: |a - b| / |a%s| = %.3g%s (tolerance %g); per tensor at most %.3g (%s)\n", compared,
                prefix.c_str(), from.empty() ? "" : " - a0", overall, identical ? ", bit-identical" : "", tol, worst, worst_name.c_str());
    return overall <= tol ? 0 : 1;
  });
}
