// Gradient checks in double of every layer, with respect to its inputs and all its parameters.
#include <doctest/doctest.h>

#include "nn/block_pointnet.h"
#include "nn/conv1d.h"
#include "nn/mlp.h"
#include "nn/transformer.h"
#include "tests/autograd/gradcheck.h"

using namespace nn;
using ag::testing::GradCheckOptions;
using T = Tensor<double>;
using Ts = std::vector<T>;

namespace {

// Gradient-checks forward(inputs) with respect to the inputs and every parameter of `m`.
template <typename F>
ag::testing::GradCheckResult check_layer(Module<double>& m, const Ts& inputs, F forward, GradCheckOptions opts = {}) {
  auto params = m.named_parameters();
  Ts all = inputs;
  for (auto& [name, p] : params) all.push_back(*p);
  return ag::testing::gradcheck(
      [&](const Ts& x) {
        for (size_t k = 0; k < params.size(); ++k) *params[k].second = x[inputs.size() + k];
        return forward(Ts(x.begin(), x.begin() + inputs.size()));
      },
      all, opts);
}

#define CHECK_LAYER(...)                          \
  do {                                            \
    auto layer_result = check_layer(__VA_ARGS__); \
    INFO(layer_result.message);                   \
    CHECK(layer_result.ok);                       \
  } while (0)

T rnd(ag::Shape s, ag::Rng& rng) { return T::uniform(s, rng, -1, 1); }

}  // namespace

TEST_CASE("gradcheck Linear, LayerNorm, Embedding, Dropout, MLP") {
  ag::Rng rng(1);
  Linear<double> lin(3, 4, rng);
  CHECK_LAYER(lin, {rnd({2, 5, 3}, rng)}, [&](const Ts& x) { return lin.forward(x[0]); });
  Linear<double> nobias(3, 2, rng, false);
  CHECK_LAYER(nobias, {rnd({4, 3}, rng)}, [&](const Ts& x) { return nobias.forward(x[0]); });
  LayerNorm<double> ln(5);
  CHECK_LAYER(ln, {rnd({3, 5}, rng)}, [&](const Ts& x) { return ln.forward(x[0]); });
  Embedding<double> emb(6, 3, rng);
  ag::Index idx(ag::Shape{2, 2}, {5, 0, 5, 2});
  CHECK_LAYER(emb, {}, [&](const Ts&) { return emb.forward(idx); });
  // A fresh dropout with the same seed per evaluation draws the same mask every time.
  CHECK_LAYER(lin, {rnd({4, 3}, rng)}, [&](const Ts& x) {
    Dropout<double> drop(0.3, 5);
    return drop.forward(lin.forward(x[0]));
  });
  for (Activation a : {Activation::relu, Activation::gelu, Activation::tanh, Activation::leaky_relu}) {
    MLP<double> mlp({3, 6, 6, 2}, a, rng);
    INFO("activation ", activation_name(a));
    CHECK_LAYER(mlp, {rnd({4, 3}, rng)}, [&](const Ts& x) { return mlp.forward(x[0]); });
  }
}

TEST_CASE("gradcheck NormMLP (Linear, LayerNorm, ReLU, dropout), in eval and in train mode") {
  ag::Rng rng(11);
  NormMLP<double> mlp({5, 7, 3}, 0.25, rng);
  CHECK(mlp.named_parameters().size() == 6);  // two linear layers and one LayerNorm, each weight and bias
  mlp.eval();
  CHECK_LAYER(mlp, {rnd({4, 5}, rng)}, [&](const Ts& x) { return mlp.forward(x[0]); });
  // Train mode: reseeded before every evaluation, the same dropout masks each time.
  mlp.train();
  const T x = rnd({2, 3, 5}, rng);
  CHECK_LAYER(mlp, {x}, [&](const Ts& in) {
    mlp.reseed(3);
    return mlp.forward(in[0]);
  });
  // Dropout is on in train mode (some outputs zeroed, p = 0.25 over 18 values) and off in eval mode.
  mlp.reseed(3);
  const std::vector<double> trained = mlp.forward(x).to_vector();
  mlp.eval();
  const std::vector<double> evaluated = mlp.forward(x).to_vector();
  CHECK(trained != evaluated);
  int zeros = 0;
  for (double v : trained) zeros += v == 0;
  CHECK(zeros > 0);
}

TEST_CASE("gradcheck PointNet and the masked max-pool") {
  ag::Rng rng(2);
  PointNet<double> pn(4, 6, 3, rng, Activation::gelu);  // gelu: no kinks for the finite differences
  CHECK_LAYER(pn, {rnd({2, 3, 5, 4}, rng)}, [&](const Ts& x) { return pn.forward(x[0]); });
  // Mask with a set that has no valid point at all (pools to zeros).
  ag::Mask valid(ag::Shape{3, 5}, {1, 0, 1, 1, 0,  //
                                   0, 0, 0, 0, 0,  //
                                   0, 1, 0, 0, 0});
  CHECK_LAYER(pn, {rnd({3, 5, 4}, rng)}, [&](const Ts& x) { return pn.forward(x[0], &valid); });
  auto r = ag::testing::gradcheck([&](const Ts& x) { return masked_max_pool(x[0], valid); },
                                  {ag::testing::random_distinct({3, 5, 2}, rng)});
  INFO(r.message);
  CHECK(r.ok);
}

TEST_CASE("gradcheck the released code's block PointNet, with and without a mask") {
  ag::Rng rng(21);
  BlockPointNet<double> pn(4, {3, 5, 4}, 6, rng);
  CHECK(pn.out_width() == 6);
  CHECK_LAYER(pn, {rnd({2, 3, 5, 4}, rng)}, [&](const Ts& x) { return pn.forward(x[0]); });
  ag::Mask valid(ag::Shape{3, 5}, {1, 0, 1, 1, 0,  //
                                   0, 0, 0, 0, 0,  //
                                   0, 1, 0, 0, 0});
  CHECK_LAYER(pn, {rnd({3, 5, 4}, rng)}, [&](const Ts& x) { return pn.forward(x[0], &valid); });
}

TEST_CASE("block PointNet: invalid points change nothing, the order of points neither") {
  ag::Rng rng(22);
  BlockPointNet<float> pn(3, {4, 8}, 5, rng);
  std::vector<float> v(2 * 4 * 3);
  for (float& x : v) x = float(rng.normal());
  const Tensor<float> points = Tensor<float>::from_values({2, 4, 3}, v);
  const ag::Mask valid(ag::Shape{2, 4}, {1, 1, 0, 1, 1, 0, 0, 1});
  const std::vector<float> y = pn.forward(points, &valid).to_vector();
  REQUIRE(y.size() == 2 * 5);
  std::vector<float> changed = v;
  for (int k = 0; k < 3; ++k) changed[2 * 3 + k] = 100, changed[(4 + 1) * 3 + k] = -50;  // invalid points
  CHECK(pn.forward(Tensor<float>::from_values({2, 4, 3}, changed), &valid).to_vector() == y);
  std::vector<float> swapped = v;  // the first set's points 0 and 3 swapped (both valid)
  for (int k = 0; k < 3; ++k) std::swap(swapped[k], swapped[3 * 3 + k]);
  const std::vector<float> z = pn.forward(Tensor<float>::from_values({2, 4, 3}, swapped), &valid).to_vector();
  for (size_t k = 0; k < y.size(); ++k) CHECK(z[k] == doctest::Approx(y[k]).epsilon(1e-6));
}

TEST_CASE("masked max-pool: invalid points never win, empty sets give zeros") {
  Tensor<float> f = Tensor<float>::from_values({2, 3, 1}, {5, 1, 2, -4, -3, 9});
  ag::Mask valid(ag::Shape{2, 3}, {0, 1, 1, 0, 0, 0});
  CHECK(masked_max_pool(f, valid).to_vector() == std::vector<float>{2, 0});
}

TEST_CASE("gradcheck MultiheadAttention: self, cross and every mask") {
  ag::Rng rng(3);
  MultiheadAttention<double> mha(6, 2, rng);
  // Non-zero biases so that their gradients are exercised.
  for (int64_t i = 0; i < mha.in_proj_bias.numel(); ++i) mha.in_proj_bias.data()[i] = rng.uniform(-0.5, 0.5);
  GradCheckOptions opts{.step = 1e-6, .tolerance = 1e-6};
  CHECK_LAYER(
      mha, {rnd({2, 3, 6}, rng)}, [&](const Ts& x) { return mha.forward(x[0], x[0], x[0]); }, opts);
  CHECK_LAYER(
      mha, {rnd({2, 3, 6}, rng), rnd({2, 4, 6}, rng)}, [&](const Ts& x) { return mha.forward(x[0], x[1], x[1]); },
      opts);
  ag::Mask padding(ag::Shape{2, 4}, {0, 0, 1, 1, 0, 1, 0, 0});
  CHECK_LAYER(
      mha, {rnd({2, 3, 6}, rng), rnd({2, 4, 6}, rng)},
      [&](const Ts& x) { return mha.forward(x[0], x[1], x[1], {.key_padding_mask = &padding}); }, opts);
  CHECK_LAYER(
      mha, {rnd({2, 4, 6}, rng)}, [&](const Ts& x) { return mha.forward(x[0], x[0], x[0], {.causal = true}); }, opts);
  ag::Mask align = alignment_mask(4, 1);
  CHECK_LAYER(
      mha, {rnd({1, 4, 6}, rng), rnd({1, 4, 6}, rng)},
      [&](const Ts& x) { return mha.forward(x[0], x[1], x[1], {.attn_mask = &align}); }, opts);
}

TEST_CASE("gradcheck Transformer encoder and decoder layers and stacks") {
  ag::Rng rng(4);
  for (Activation a : {Activation::relu, Activation::gelu}) {
    INFO("activation ", activation_name(a));
    TransformerConfig c{.d = 4, .heads = 2, .ff = 6, .dropout = 0.0, .activation = a};
    TransformerEncoderLayer<double> enc(c, rng);
    CHECK_LAYER(enc, {rnd({2, 3, 4}, rng)}, [&](const Ts& x) { return enc.forward(x[0]); });
    TransformerDecoderLayer<double> dec(c, rng);
    ag::Mask align = alignment_mask(3, 1);
    CHECK_LAYER(dec, {rnd({2, 3, 4}, rng), rnd({2, 3, 4}, rng)},
                [&](const Ts& x) { return dec.forward(x[0], x[1], {.causal = true}, {.attn_mask = &align}); });
  }
  TransformerConfig c{.d = 4, .heads = 1, .ff = 4, .dropout = 0.0, .activation = Activation::gelu};
  TransformerEncoder<double> enc(c, 2, rng);
  CHECK_LAYER(enc, {rnd({1, 3, 4}, rng)}, [&](const Ts& x) { return enc.forward(x[0]); });
  TransformerDecoder<double> dec(c, 2, rng);
  CHECK_LAYER(dec, {rnd({1, 2, 4}, rng), rnd({1, 3, 4}, rng)}, [&](const Ts& x) { return dec.forward(x[0], x[1]); });
}

TEST_CASE("gradcheck Conv1d and the temporal discriminator") {
  ag::Rng rng(5);
  Conv1d<double> conv(3, 2, 4, rng, 2, 1);
  CHECK_LAYER(conv, {rnd({2, 3, 9}, rng)}, [&](const Ts& x) { return conv.forward(x[0]); });
  Conv1d<double> plain(2, 3, 3, rng);
  CHECK_LAYER(plain, {rnd({1, 2, 5}, rng)}, [&](const Ts& x) { return plain.forward(x[0]); });
  TemporalDiscriminator<double> disc(5, {4, 6}, rng);
  CHECK_LAYER(disc, {ag::testing::random_away_from_zero({2, 8, 5}, rng)},
              [&](const Ts& x) { return disc.forward(x[0]); });
}

TEST_CASE("Conv1d output length and values known by hand") {
  ag::Rng rng(6);
  Conv1d<float> conv(1, 1, 2, rng, 2, 1);
  std::fill_n(conv.weight.data(), 2, 1.0f);
  conv.bias.data()[0] = 0.5f;
  // Padded input 0 1 2 3 4 0; windows (0,1) (2,3) (4,0).
  Tensor<float> y = conv.forward(Tensor<float>::from_values({1, 1, 4}, {1, 2, 3, 4}));
  CHECK(y.shape() == ag::Shape{1, 1, 3});
  CHECK(y.to_vector() == std::vector<float>{1.5f, 5.5f, 4.5f});
  TemporalDiscriminator<float> disc(132, {64, 128}, rng);
  CHECK(disc.forward(Tensor<float>::zeros({3, 30, 132})).shape() == ag::Shape{3, 30});  // a score per frame
}
