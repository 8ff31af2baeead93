// The block PointNet's fused op (autograd/pointnet_op.cpp) against the same net composed of
// plain ops, at the widths and pair count of the `paper` preset's per-sensor net (21 sets, so
// that the last chunk is a partial one): outputs and every gradient.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "nn/block_pointnet.h"
#include "nn/mlp.h"

using namespace nn;

namespace {

// The net as the released code writes it (model/pointnet.py), one plain op at a time.
// With `unbiased` the norm is the released code's own, (x - mean) / sqrt(var + eps) with torch's
// var() over D - 1, written out op by op.
template <typename T>
Tensor<T> composed(BlockPointNet<T>& net, size_t blocks, const Tensor<T>& points, const ag::Mask& valid,
                   bool unbiased = false) {
  std::map<std::string, Tensor<T>> p;
  for (auto& [name, t] : net.named_parameters()) p[name] = *t;
  const auto layer = [&](const std::string& name, const Tensor<T>& x) {
    return ag::linear(x, p.at(name + ".weight"), p.at(name + ".bias"));
  };
  const auto norm = [unbiased](const Tensor<T>& x) {
    const int64_t d = x.dim(-1);
    if (!unbiased) return ag::layer_norm(x, Tensor<T>::full({d}, T(1)), Tensor<T>::zeros({d}));
    const Tensor<T> centred = ag::sub(x, ag::mean(x, -1, true));
    const Tensor<T> var = ag::mul_scalar(ag::sum(ag::mul(centred, centred), -1, true), T(1) / T(d - 1));
    return ag::div(centred, ag::sqrt(ag::add_scalar(var, T(1e-5))));
  };
  Tensor<T> x = points;
  for (size_t k = 0; k < blocks; ++k) {
    const std::string b = "blocks." + std::to_string(k) + ".";
    const Tensor<T> local = ag::relu(layer(b + "0", x));
    const Tensor<T> h = layer(b + "2", ag::relu(layer(b + "1", local)));
    const Tensor<T> global = masked_max_pool(h, valid);
    if (k + 1 == blocks) {
      x = ag::relu(norm(global));
      break;
    }
    std::vector<int64_t> one_point = global.shape().dims();
    one_point.insert(one_point.end() - 1, 1);
    const Tensor<T> spread = ag::add(Tensor<T>::zeros(local.shape()), ag::reshape(global, one_point));
    const Tensor<T> both = ag::concat<T>({spread, local}, -1);
    x = ag::relu(norm(ag::add(both, layer(b + "mix", both))));
  }
  return layer("out", x);
}

struct Case {
  ag::Rng rng{31};
  BlockPointNet<float> net;
  Tensor<float> points;
  ag::Mask valid;
  Tensor<float> upstream;
  bool unbiased;
  explicit Case(bool recompute, bool unbiased_ = false)
      : net(12, {8, 8, 8, 16}, 16, rng, {.recompute = recompute, .unbiased_variance = unbiased_}), unbiased(unbiased_) {
    const int64_t frames = 3, sensors = 7, pairs = 20, features = 12;
    std::vector<float> v(frames * sensors * pairs * features);
    for (float& x : v) x = float(rng.normal());
    points = Tensor<float>::from_values({frames, sensors, pairs, features}, v);
    std::vector<uint8_t> m(frames * sensors * pairs);
    for (size_t i = 0; i < m.size(); ++i) m[i] = rng.uniform() < 0.8;
    for (int64_t p = 0; p < pairs; ++p) m[5 * pairs + p] = 0;  // one sensor with no valid pair
    valid = ag::Mask(ag::Shape{frames, sensors, pairs}, m);
    std::vector<float> g(frames * sensors * 16);
    for (float& x : g) x = float(rng.normal());
    upstream = Tensor<float>::from_values({frames, sensors, 16}, g);
  }
  // The output and the gradients of every parameter and of the points, in one list.
  std::vector<std::vector<float>> run(bool fused) {
    for (auto& [name, t] : net.named_parameters()) t->zero_grad();
    Tensor<float> x = points.detach();
    x.set_requires_grad();
    const Tensor<float> y = fused ? net.forward(x, &valid) : composed(net, 4, x, valid, unbiased);
    ag::sum(ag::mul(y, upstream)).backward();
    std::vector<std::vector<float>> all{y.to_vector(), x.grad().to_vector()};
    for (auto& [name, t] : net.named_parameters()) all.push_back(t->grad().to_vector());
    return all;
  }
};

float worst_relative(const std::vector<float>& a, const std::vector<float>& b) {
  float scale = 1e-6f, worst = 0;
  for (float v : b) scale = std::max(scale, std::abs(v));
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]) / scale);
  return worst;
}

}  // namespace

TEST_CASE("block PointNet: the fused op equals the composed ops, output and every gradient") {
  Case c(false);
  const std::vector<std::vector<float>> fused = c.run(true), plain = c.run(false);
  REQUIRE(fused.size() == plain.size());
  for (size_t k = 0; k < fused.size(); ++k) {
    INFO("item ", k, " (0: output, 1: points, then the parameters in order)");
    REQUIRE(fused[k].size() == plain[k].size());
    CHECK(worst_relative(fused[k], plain[k]) < 1e-5f);
  }
  // The sensor with no valid pair pools to zeros, so its output is the out layer's bias.
  const std::vector<float> bias = c.net.named_parameters().back().second->to_vector();
  for (int64_t j = 0; j < 16; ++j) CHECK(fused[0][5 * 16 + j] == bias[j]);
}

TEST_CASE("block PointNet: the released code's norm (variance over D - 1) equals its composed ops too") {
  Case c(false, true), biased(false);
  const std::vector<std::vector<float>> fused = c.run(true), plain = c.run(false), other = biased.run(true);
  REQUIRE(fused.size() == plain.size());
  for (size_t k = 0; k < fused.size(); ++k) {
    INFO("item ", k, " (0: output, 1: points, then the parameters in order)");
    CHECK(worst_relative(fused[k], plain[k]) < 1e-5f);
  }
  // And it is another function than LayerNorm's (normalised values smaller by sqrt((D-1)/D)).
  CHECK(worst_relative(fused[0], other[0]) > 1e-3f);
}

TEST_CASE("block PointNet: computing the forward again in the backward gives the same bits as keeping it") {
  Case kept(false), again(true);
  const std::vector<std::vector<float>> a = kept.run(true), b = again.run(true);
  REQUIRE(a.size() == b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    INFO("item ", k, " differs by ", worst_relative(a[k], b[k]));
    CHECK(a[k] == b[k]);
  }
}

TEST_CASE("block PointNet: the fused op gives the same bits on one thread and on two") {
  Case c(true);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const std::vector<std::vector<float>> one = c.run(true);
  omp_set_num_threads(2);
  const std::vector<std::vector<float>> two = c.run(true);
  omp_set_num_threads(threads);
  CHECK(one == two);
}
