// Gradient checks of the fused ops.
#include <doctest/doctest.h>

#include "tests/autograd/gradcheck.h"

using namespace ag;
using namespace ag::testing;
using T = Tensor<double>;
using Ts = std::vector<T>;

GRADCHECK_OP(softmax) {
  Rng rng(51);
  for (int rank = 1; rank <= 4; ++rank)
    CHECK_GRADIENTS([](const Ts& x) { return softmax(x[0]); },
                    {random_tensor(random_shape(rng, rank, 1, 4), rng, -2, 2)});
  CHECK_GRADIENTS([](const Ts& x) { return mul(x[0], softmax(x[0])); }, {random_tensor({3, 4}, rng)});
}

GRADCHECK_OP(log_softmax) {
  Rng rng(52);
  for (int rank = 1; rank <= 4; ++rank)
    CHECK_GRADIENTS([](const Ts& x) { return log_softmax(x[0]); },
                    {random_tensor(random_shape(rng, rank, 1, 4), rng, -2, 2)});
}

GRADCHECK_OP(layer_norm) {
  Rng rng(53);
  auto ln = [](const Ts& x) { return layer_norm(x[0], x[1], x[2]); };
  CHECK_GRADIENTS(ln, {random_tensor({5}, rng), random_tensor({5}, rng), random_tensor({5}, rng)});
  CHECK_GRADIENTS(ln, {random_tensor({2, 3, 4}, rng), random_tensor({4}, rng), random_tensor({4}, rng)});
}

GRADCHECK_OP(linear) {
  Rng rng(54);
  auto lin = [](const Ts& x) { return linear(x[0], x[1], x[2]); };
  CHECK_GRADIENTS(lin, {random_tensor({4, 3}, rng), random_tensor({5, 3}, rng), random_tensor({5}, rng)});
  CHECK_GRADIENTS(lin, {random_tensor({2, 3, 4}, rng), random_tensor({2, 4}, rng), random_tensor({2}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return linear(x[0], x[1]); },
                  {random_tensor({3}, rng), random_tensor({2, 3}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return linear(x[0], x[0]); }, {random_tensor({3, 3}, rng)});  // reuse
}

GRADCHECK_OP(cosine_similarity) {
  Rng rng(55);
  auto cs = [](int axis) { return [axis](const Ts& x) { return cosine_similarity(x[0], x[1], axis); }; };
  CHECK_GRADIENTS(cs(-1), {random_tensor({4, 3}, rng), random_tensor({4, 3}, rng)});
  CHECK_GRADIENTS(cs(0), {random_tensor({3, 2, 2}, rng), random_tensor({3, 2, 2}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return cosine_similarity(x[0], x[0]); }, {random_tensor({2, 5}, rng)});
  // Safe at zero length: with |a| below eps the gradient stays finite and correct.
  CHECK_GRADIENTS([](const Ts& x) { return cosine_similarity(x[0], x[1], -1, 0.5); },
                  {random_tensor({3, 3}, rng, -0.1, 0.1), random_tensor({3, 3}, rng)});
}

GRADCHECK_OP(checkpoint) {
  Rng rng(56);
  // A two-layer net inside the checkpoint: its weights are captured, its input passed.
  const auto net = [](const T& W1, const T& W2) {
    return [W1, W2](const Ts& in) { return linear(tanh(linear(in[0], W1)), W2); };
  };
  CHECK_GRADIENTS([&](const Ts& x) { return checkpoint<double>(net(x[1], x[2]), {x[0]}, {x[1], x[2]}); },
                  {random_tensor({4, 3}, rng), random_tensor({5, 3}, rng), random_tensor({2, 5}, rng)});
  // Two inputs, one of them used twice, and the result used again outside.
  CHECK_GRADIENTS(
      [](const Ts& x) {
        const T y = checkpoint<double>([](const Ts& in) { return mul(in[0], add(in[0], in[1])); }, {x[0], x[1]});
        return mul(y, x[0]);
      },
      {random_tensor({2, 3}, rng), random_tensor({2, 3}, rng)});
}

TEST_CASE("checkpoint: the same values and gradients as without it, and no graph kept inside") {
  Rng rng(57);
  T x = random_tensor({6, 4}, rng), W = random_tensor({3, 4}, rng);
  x.set_requires_grad(), W.set_requires_grad();
  const auto f = [&W](const Ts& in) { return relu(linear(mul(in[0], in[0]), W)); };
  T plain = sum(f({x}));
  plain.backward();
  const T gx = x.grad(), gW = W.grad();
  x.zero_grad(), W.zero_grad();
  const T y = checkpoint<double>(f, {x}, {W});
  CHECK(y.op() == OpKind::checkpoint);
  CHECK(y.node().inputs.size() == 2);  // x and W only: f's own nodes were not kept
  T total = sum(y);
  CHECK(total.item() == plain.item());
  total.backward();
  CHECK(x.grad().to_vector() == gx.to_vector());
  CHECK(W.grad().to_vector() == gW.to_vector());
  // Without any gradient-taking input or capture it records nothing.
  const T c = random_tensor({2, 4}, rng);
  CHECK(!checkpoint<double>([](const Ts& in) { return mul(in[0], in[0]); }, {c}).requires_grad());
}

// The block PointNet op; x[0] is the points, then each block's weights in PointNetBlock's order.
namespace {
std::vector<T> pointnet_weights(int64_t in, const std::vector<int64_t>& widths, Rng& rng) {
  std::vector<T> w;
  for (size_t k = 0; k < widths.size(); ++k) {
    const int64_t n = widths[k];
    for (const Shape& s : {Shape{n, in}, Shape{n}, Shape{n, n}, Shape{n}, Shape{n, n}, Shape{n}})
      w.push_back(random_tensor(s, rng));
    if (k + 1 < widths.size()) w.push_back(random_tensor({2 * n, 2 * n}, rng)), w.push_back(random_tensor({2 * n}, rng));
    in = 2 * n;
  }
  return w;
}

Fn pointnet_of(size_t blocks, const Mask* valid, bool recompute = false, bool unbiased = false) {
  return [blocks, valid, recompute, unbiased](const Ts& x) {
    std::vector<PointNetBlock<double>> b(blocks);
    size_t i = 1;
    for (size_t k = 0; k < blocks; ++k) {
      PointNetBlock<double>& p = b[k];
      for (T* t : {&p.first_weight, &p.first_bias, &p.second_weight, &p.second_bias, &p.third_weight, &p.third_bias})
        *t = x[i++];
      if (k + 1 < blocks) p.mix_weight = x[i++], p.mix_bias = x[i++];
    }
    return block_pointnet(x[0], valid, b, {.recompute = recompute, .unbiased_variance = unbiased});
  };
}

Ts with_points(const T& points, const Ts& weights) {
  Ts all{points};
  all.insert(all.end(), weights.begin(), weights.end());
  return all;
}
}  // namespace

GRADCHECK_OP(block_pointnet) {
  Rng rng(58);
  // No mask, one chunk.
  CHECK_GRADIENTS(pointnet_of(3, nullptr), with_points(random_tensor({2, 3, 5, 4}, rng), pointnet_weights(4, {3, 5, 4}, rng)));
  // A mask with an empty set (its output is zero and passes no gradient).
  const Mask valid(Shape{3, 5}, {1, 0, 1, 1, 0,  //
                                 0, 0, 0, 0, 0,  //
                                 0, 1, 0, 0, 0});
  const Ts masked = with_points(random_tensor({3, 5, 4}, rng), pointnet_weights(4, {3, 2}, rng));
  CHECK_GRADIENTS(pointnet_of(2, &valid), masked);
  CHECK_GRADIENTS(pointnet_of(2, &valid, /*recompute=*/true), masked);  // the forward again in the backward
  // 70 sets of 4 points: two chunks of sets, so two ranges of weight gradients are added.
  std::vector<uint8_t> some(70 * 4);
  for (uint8_t& v : some) v = rng.uniform() < 0.7;
  const Mask many(Shape{70, 4}, some);
  GradCheckOptions sample;
  sample.max_elements = 150;
  CHECK_GRADIENTS(pointnet_of(2, &many, true), with_points(random_tensor({70, 4, 3}, rng), pointnet_weights(3, {2, 3}, rng)),
                  sample);
  // Widths the op computes with its fixed-width loops (4, 8, 16, 24, 26, 32, 64) rather than Eigen's GEMM.
  const Mask some_valid(Shape{6, 5}, std::vector<uint8_t>{1, 1, 0, 1, 1, 0, 1, 1, 1, 1, 1, 0, 0, 0, 0,  //
                                                          1, 1, 1, 1, 1, 0, 0, 1, 0, 1, 1, 1, 1, 0, 1});
  GradCheckOptions sampled;
  sampled.max_elements = 120;
  CHECK_GRADIENTS(pointnet_of(2, &some_valid),
                  with_points(random_tensor({6, 5, 8}, rng), pointnet_weights(8, {8, 16}, rng)), sampled);
  CHECK_GRADIENTS(pointnet_of(2, &some_valid, true),
                  with_points(random_tensor({6, 5, 24}, rng), pointnet_weights(24, {4, 32}, rng)), sampled);
  // One block: the last block alone (no mix layer).
  CHECK_GRADIENTS(pointnet_of(1, nullptr), with_points(random_tensor({4, 2, 3}, rng), pointnet_weights(3, {3}, rng)));
  // The released code's norm (the variance over D - 1), kept and computed again, and through the
  // fixed-width loops.
  CHECK_GRADIENTS(pointnet_of(2, &valid, false, /*unbiased=*/true), masked);
  CHECK_GRADIENTS(pointnet_of(2, &valid, true, true), masked);
  CHECK_GRADIENTS(pointnet_of(2, &some_valid, false, true),
                  with_points(random_tensor({6, 5, 26}, rng), pointnet_weights(26, {8, 16}, rng)), sampled);
  // Width 1 has no unbiased variance: a clear error, not a division by zero.
  CHECK_THROWS(pointnet_of(1, nullptr, false, true)(with_points(random_tensor({4, 2, 3}, rng), pointnet_weights(3, {1}, rng))));
}
