// The module system: the parameter tree and its names, counts, modes and initialisation.
#include <doctest/doctest.h>

#include "nn/conv1d.h"
#include "nn/mlp.h"
#include "nn/transformer.h"

using namespace nn;

namespace {
// A module with a member child, a vector of children and its own parameter, as a model is built.
struct Toy : Module<float> {
  explicit Toy(ag::Rng& rng) : head(4, 2, rng), trunk({3, 5, 4}, Activation::relu, rng) {
    scale = Tensor<float>::ones({2});
    this->register_parameter("scale", &scale);
    this->register_module("trunk", &trunk);
    this->register_module("head", &head);
  }
  Linear<float> head;
  MLP<float> trunk;
  Tensor<float> scale;
};
}  // namespace

TEST_CASE("parameters have dotted names in registration order and are counted") {
  ag::Rng rng(1);
  Toy toy(rng);
  std::vector<std::string> names;
  for (auto& [name, p] : toy.named_parameters()) names.push_back(name);
  CHECK(names == std::vector<std::string>{"scale", "trunk.0.weight", "trunk.0.bias", "trunk.1.weight", "trunk.1.bias",
                                          "head.weight", "head.bias"});
  CHECK(toy.parameter_count() == 2 + (3 * 5 + 5) + (5 * 4 + 4) + (4 * 2 + 2));
  CHECK(toy.parameter("trunk.1.bias").shape() == ag::Shape{4});
  CHECK_THROWS_WITH_AS(toy.parameter("trunk.2.weight"), doctest::Contains("no parameter named 'trunk.2.weight'"),
                       ag::Error);
  for (auto& [name, p] : toy.named_parameters()) CHECK(p->requires_grad());
}

TEST_CASE("transformer parameter names follow PyTorch's") {
  ag::Rng rng(2);
  TransformerConfig c{.d = 8, .heads = 2, .ff = 16};
  TransformerDecoder<float> dec(c, 2, rng);
  std::vector<std::string> names;
  for (auto& [name, p] : dec.named_parameters()) names.push_back(name);
  CHECK(names.size() == 2 * 18);
  CHECK(names[0] == "layers.0.self_attn.in_proj_weight");
  CHECK(names[2] == "layers.0.self_attn.out_proj.weight");
  CHECK(names[4] == "layers.0.multihead_attn.in_proj_weight");
  CHECK(names[8] == "layers.0.linear1.weight");
  CHECK(names[17] == "layers.0.norm3.bias");
  CHECK(names[18] == "layers.1.self_attn.in_proj_weight");
}

TEST_CASE("train and eval mode reach every descendant; dropout is off in eval mode") {
  ag::Rng rng(3);
  TransformerConfig c{.d = 8, .heads = 2, .ff = 16, .dropout = 0.5};
  TransformerEncoderLayer<float> layer(c, rng);
  CHECK(layer.is_training());
  layer.eval();
  CHECK(!layer.self_attn.is_training());
  CHECK(!layer.self_attn.out_proj.is_training());
  Tensor<float> x = Tensor<float>::randn({2, 3, 8}, rng);
  CHECK(layer.forward(x).to_vector() == layer.forward(x).to_vector());  // deterministic in eval
  layer.train();
  CHECK(layer.self_attn.is_training());
  CHECK(layer.forward(x).to_vector() != layer.forward(x).to_vector());  // dropout draws anew

  Dropout<float> drop(0.25, 9);
  Tensor<float> ones = Tensor<float>::ones({10000});
  std::vector<float> y = drop.forward(ones).to_vector();
  int zeros = 0;
  for (float v : y) {
    CHECK((v == 0 || std::abs(v - 1 / 0.75f) < 1e-6f));
    zeros += v == 0;
  }
  CHECK(std::abs(zeros / 10000.0 - 0.25) < 0.02);
  Dropout<float> same(0.25, 9);
  CHECK(same.forward(ones).to_vector() == y);  // seeded
  drop.eval();
  CHECK(drop.forward(ones).to_vector() == ones.to_vector());
}

TEST_CASE("initialisation follows PyTorch's default distributions") {
  ag::Rng rng(4);
  Linear<float> lin(100, 50, rng);
  const float bound = 1 / std::sqrt(100.0f);
  float lo = 1, hi = -1;
  for (float w : lin.weight.to_vector()) lo = std::min(lo, w), hi = std::max(hi, w);
  CHECK(lo >= -bound);
  CHECK(hi <= bound);
  CHECK(hi > 0.9f * bound);  // the whole range is used
  for (float b : lin.bias.to_vector()) CHECK(std::abs(b) <= bound);
  LayerNorm<float> ln(7);
  CHECK(ln.weight.to_vector() == std::vector<float>(7, 1));
  CHECK(ln.bias.to_vector() == std::vector<float>(7, 0));
  MultiheadAttention<float> mha(16, 4, rng);
  const float xavier = std::sqrt(6.0f / (16 + 48));
  for (float w : mha.in_proj_weight.to_vector()) CHECK(std::abs(w) <= xavier);
  CHECK(mha.in_proj_bias.to_vector() == std::vector<float>(48, 0));
  Conv1d<float> conv(3, 5, 4, rng);
  for (float w : conv.weight.to_vector()) CHECK(std::abs(w) <= 1 / std::sqrt(12.0f));
  // The same seed builds the same weights.
  ag::Rng a(11), b(11);
  CHECK(Linear<float>(4, 3, a).weight.to_vector() == Linear<float>(4, 3, b).weight.to_vector());
}

TEST_CASE("layers reject bad shapes with clear messages") {
  ag::Rng rng(5);
  MultiheadAttention<float> mha(8, 2, rng);
  Tensor<float> x = Tensor<float>::zeros({2, 3, 8});
  CHECK_THROWS_WITH_AS(MultiheadAttention<float>(10, 4, rng), doctest::Contains("not divisible by 4 heads"), ag::Error);
  CHECK_THROWS_WITH_AS(mha.forward(Tensor<float>::zeros({2, 3, 7}), x, x),
                       doctest::Contains("query of shape [2, 3, 7]"), ag::Error);
  ag::Mask all_blocked(ag::Shape{3, 3}, std::vector<uint8_t>(9, 1));
  CHECK_THROWS_WITH_AS(mha.forward(x, x, x, {.attn_mask = &all_blocked}),
                       doctest::Contains("every key is masked for query 0"), ag::Error);
  Conv1d<float> conv(3, 4, 5, rng);
  CHECK_THROWS_WITH_AS(conv.forward(Tensor<float>::zeros({1, 3, 4})), doctest::Contains("shorter than the kernel 5"),
                       ag::Error);
  CHECK_THROWS_WITH_AS(conv.forward(Tensor<float>::zeros({1, 2, 9})), doctest::Contains("expected [B, 3, L]"),
                       ag::Error);
  PointNet<float> pn(3, 8, 2, rng);
  ag::Mask wrong(ag::Shape{2, 4}, std::vector<uint8_t>(8, 1));
  CHECK_THROWS_WITH_AS(pn.forward(Tensor<float>::zeros({2, 5, 3}), &wrong), doctest::Contains("mask of shape [2, 4]"),
                       ag::Error);
}

TEST_CASE("alignment mask: query i sees the prefix and key i only") {
  ag::Mask m = alignment_mask(4, 1);
  const std::vector<uint8_t> want{0, 1, 1, 1,  //
                                  0, 0, 1, 1,  //
                                  0, 1, 0, 1,  //
                                  0, 1, 1, 0};
  CHECK(m.values == want);
}

TEST_CASE("the released alignment mask: query 0 sees every key, query i key i only") {
  ag::Mask m = released_alignment_mask(4);
  const std::vector<uint8_t> want{0, 0, 0, 0,  //
                                  1, 0, 1, 1,  //
                                  1, 1, 0, 1,  //
                                  1, 1, 1, 0};
  CHECK(m.values == want);
}

TEST_CASE("sinusoidal encoding values") {
  Tensor<float> pe = sinusoidal_encoding<float>(3, 4);
  CHECK(pe.at({0, 0}) == 0);
  CHECK(pe.at({0, 1}) == 1);
  CHECK(pe.at({1, 0}) == doctest::Approx(std::sin(1.0)));
  CHECK(pe.at({2, 2}) == doctest::Approx(std::sin(2.0 / 100.0)));
  CHECK(pe.at({2, 3}) == doctest::Approx(std::cos(2.0 / 100.0)));
}

TEST_CASE("reseeding replays the same dropout masks") {
  ag::Rng rng(7);
  TransformerConfig c{.d = 8, .heads = 2, .ff = 16, .dropout = 0.5};
  TransformerEncoderLayer<float> layer(c, rng);
  Tensor<float> x = Tensor<float>::randn({2, 3, 8}, rng);
  layer.reseed(42);
  const std::vector<float> first = layer.forward(x).to_vector();
  CHECK(layer.forward(x).to_vector() != first);
  layer.reseed(42);
  CHECK(layer.forward(x).to_vector() == first);
  layer.reseed(43);
  CHECK(layer.forward(x).to_vector() != first);
}
