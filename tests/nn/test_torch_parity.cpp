// Parity with PyTorch 1.13: each case loads one fixture of tests/fixtures/torch (written by
// tools/make_torch_fixtures.py; its README lists what each holds), builds the same nn layer in
// float, copies the weights in by name, runs forward and backward with the fixture's upstream
// gradient and requires the output and every gradient to agree to
// |a - b| <= 1e-5 max(1, |b|), b being PyTorch's value. No PyTorch at test time.
//
// Legend: B batch, L sequence length, Lq query length, Lk key length, d model width.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <string>

#include "nn/attention.h"
#include "nn/checkpoint.h"
#include "nn/conv1d.h"
#include "nn/linear.h"
#include "nn/mlp.h"
#include "nn/optim.h"
#include "nn/transformer.h"

namespace {

using ag::Tensor;
using F = Tensor<float>;

constexpr double kTolerance = 1e-5;

nn::Checkpoint load_fixture(const std::string& name) {
  return nn::load_checkpoint(std::string(MESHRET_FIXTURES) + "/torch/" + name + ".ckpt");
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

// Requires actual to have expected's shape and every element to be within the tolerance; the
// worst element is reported with its flat index.
void check_close(const std::string& what, const F& actual, const F& expected) {
  INFO(what);
  REQUIRE_MESSAGE(actual.shape() == expected.shape(), "shape ", actual.shape(), " but PyTorch's is ", expected.shape());
  double worst = 0;
  int64_t worst_at = -1;
  for (int64_t i = 0; i < expected.numel(); ++i) {
    const double a = actual.data()[i], b = expected.data()[i];
    const double err = std::abs(a - b) / std::max(1.0, std::abs(b));
    if (!(err <= worst)) worst = err, worst_at = i;  // also catches NaN
  }
  CHECK_MESSAGE(worst <= kTolerance, what, ": worst error ", worst, " at flat index ", worst_at, " (nn ",
                actual.data()[worst_at], ", PyTorch ", expected.data()[worst_at], ")");
}

// A boolean fixture mask (int64 0/1) as an ag::Mask of the same shape.
ag::Mask fixture_mask(const nn::Checkpoint& ckpt, const std::string& name) {
  const nn::StoredTensor& s = ckpt.get("mask." + name);
  std::vector<uint8_t> values;
  for (int64_t v : ckpt.int64_values("mask." + name)) values.push_back(uint8_t(v != 0));
  return ag::Mask(s.shape, values);
}

bool same_mask(const ag::Mask& a, const ag::Mask& b) { return a.shape == b.shape && a.values == b.values; }

ag::Mask causal_pattern(int64_t n) {
  std::vector<uint8_t> blocked(n * n);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < n; ++j) blocked[i * n + j] = j > i;
  return ag::Mask(ag::Shape{n, n}, blocked);
}

// Copies the fixture's "param.<name>" into every parameter of `module` (checking shapes), and
// requires the fixture to hold no parameter that the module lacks.
void copy_parameters(const nn::Checkpoint& ckpt, nn::Module<float>& module) {
  nn::load_module(ckpt, module, "param.");
  size_t stored = 0;
  for (const nn::StoredTensor& t : ckpt.tensors()) stored += starts_with(t.name, "param.");
  REQUIRE_MESSAGE(stored == module.named_parameters().size(), "the fixture holds ", stored, " parameters, the module ",
                  module.named_parameters().size());
}

// The fixture's inputs as leaves that require gradients, by name ("x", "query", ...).
std::map<std::string, F> load_inputs(const nn::Checkpoint& ckpt) {
  std::map<std::string, F> inputs;
  for (const nn::StoredTensor& t : ckpt.tensors())
    if (starts_with(t.name, "input.")) {
      F x = ckpt.tensor<float>(t.name);
      x.set_requires_grad();
      inputs.emplace(t.name.substr(6), x);
    }
  return inputs;
}

// Backpropagates the fixture's upstream gradient from `out` and compares the output and the
// gradients of every input and parameter with PyTorch's.
void check_forward_backward(const nn::Checkpoint& ckpt, nn::Module<float>& module, F out,
                            const std::map<std::string, F>& inputs) {
  check_close("output", out, ckpt.tensor<float>("output"));
  out.backward(ckpt.tensor<float>("upstream"));
  for (const auto& [name, x] : inputs) check_close("grad of input " + name, x.grad(), ckpt.tensor<float>("grad.input." + name));
  for (auto& [name, p] : module.named_parameters())
    check_close("grad of parameter " + name, p->grad(), ckpt.tensor<float>("grad.param." + name));
}

int64_t meta_int(const nn::Checkpoint& ckpt, const std::string& key) { return std::stoll(ckpt.metadata.at(key)); }
double meta_double(const nn::Checkpoint& ckpt, const std::string& key) { return std::stod(ckpt.metadata.at(key)); }

// One MultiheadAttention fixture: masks are passed as the fixture names them, except that a
// causal case goes through AttentionMasks::causal (after checking PyTorch's mask is that pattern).
void check_attention(const std::string& name) {
  const nn::Checkpoint ckpt = load_fixture(name);
  ag::Rng rng(1);
  nn::MultiheadAttention<float> mha(meta_int(ckpt, "d"), meta_int(ckpt, "heads"), rng);
  mha.eval();
  copy_parameters(ckpt, mha);
  std::map<std::string, F> in = load_inputs(ckpt);
  nn::AttentionMasks masks;
  ag::Mask attn, padding;
  if (meta_int(ckpt, "causal")) {
    REQUIRE(same_mask(fixture_mask(ckpt, "attn_mask"), causal_pattern(in.at("query").dim(1))));
    masks.causal = true;
  } else if (ckpt.has("mask.attn_mask")) {
    attn = fixture_mask(ckpt, "attn_mask");
    masks.attn_mask = &attn;
  }
  if (ckpt.has("mask.key_padding_mask")) {
    padding = fixture_mask(ckpt, "key_padding_mask");
    masks.key_padding_mask = &padding;
  }
  check_forward_backward(ckpt, mha, mha.forward(in.at("query"), in.at("key"), in.at("value"), masks), in);
}

void check_encoder_layer(const std::string& name, nn::Activation activation) {
  const nn::Checkpoint ckpt = load_fixture(name);
  REQUIRE(ckpt.metadata.at("activation") == nn::activation_name(activation));
  nn::TransformerConfig c;
  c.d = meta_int(ckpt, "d"), c.heads = meta_int(ckpt, "heads"), c.ff = meta_int(ckpt, "ff");
  c.dropout = 0, c.activation = activation;
  ag::Rng rng(2);
  nn::TransformerEncoderLayer<float> layer(c, rng);
  layer.eval();
  copy_parameters(ckpt, layer);
  std::map<std::string, F> in = load_inputs(ckpt);
  nn::AttentionMasks masks;
  if (meta_int(ckpt, "causal")) {
    REQUIRE(same_mask(fixture_mask(ckpt, "src_mask"), causal_pattern(in.at("x").dim(1))));
    masks.causal = true;
  }
  check_forward_backward(ckpt, layer, layer.forward(in.at("x"), masks), in);
}

void check_adam(const std::string& name, bool decoupled) {
  const nn::Checkpoint ckpt = load_fixture(name);
  nn::AdamOptions o;
  o.lr = meta_double(ckpt, "lr"), o.beta1 = meta_double(ckpt, "beta1"), o.beta2 = meta_double(ckpt, "beta2");
  o.eps = meta_double(ckpt, "eps"), o.weight_decay = meta_double(ckpt, "weight_decay");
  o.decoupled_weight_decay = decoupled;
  std::map<std::string, F> params;
  for (const nn::StoredTensor& t : ckpt.tensors())
    if (starts_with(t.name, "param.")) params.emplace(t.name.substr(6), ckpt.tensor<float>(t.name).set_requires_grad());
  std::vector<std::pair<std::string, F*>> named;
  for (auto& [n, p] : params) named.emplace_back(n, &p);
  nn::Adam<float> adam(named, o);
  for (int step = 1; step <= 2; ++step) {
    adam.zero_grad();
    for (auto& [n, p] : params) {
      const F g = ckpt.tensor<float>("grad" + std::to_string(step) + "." + n, p.shape());
      std::memcpy(p.grad_data(), g.data(), g.numel() * sizeof(float));
    }
    adam.step();
    for (auto& [n, p] : params)
      check_close("parameter " + n + " after step " + std::to_string(step), p,
                  ckpt.tensor<float>("step" + std::to_string(step) + "." + n));
  }
}

}  // namespace

TEST_CASE("torch parity: Linear") {
  const nn::Checkpoint ckpt = load_fixture("linear");
  ag::Rng rng(1);
  nn::Linear<float> linear(5, 3, rng);
  copy_parameters(ckpt, linear);
  std::map<std::string, F> in = load_inputs(ckpt);
  check_forward_backward(ckpt, linear, linear.forward(in.at("x")), in);
}

TEST_CASE("torch parity: LayerNorm") {
  const nn::Checkpoint ckpt = load_fixture("layer_norm");
  nn::LayerNorm<float> norm(6, meta_double(ckpt, "eps"));
  copy_parameters(ckpt, norm);
  std::map<std::string, F> in = load_inputs(ckpt);
  check_forward_backward(ckpt, norm, norm.forward(in.at("x")), in);
}

TEST_CASE("torch parity: MultiheadAttention without a mask") { check_attention("mha_no_mask"); }
TEST_CASE("torch parity: MultiheadAttention with a key padding mask") { check_attention("mha_key_padding"); }
TEST_CASE("torch parity: MultiheadAttention causal") { check_attention("mha_causal"); }

TEST_CASE("torch parity: MultiheadAttention with the alignment mask") {
  // The fixture's mask is built in Python as nn::alignment_mask is in C++: check they agree.
  const nn::Checkpoint ckpt = load_fixture("mha_alignment");
  REQUIRE(same_mask(fixture_mask(ckpt, "attn_mask"), nn::alignment_mask(6, 1)));
  check_attention("mha_alignment");
}

TEST_CASE("torch parity: MultiheadAttention cross-attention, Lq != Lk, arbitrary mask and key padding") {
  check_attention("mha_cross_mask");
}

TEST_CASE("torch parity: TransformerEncoderLayer relu") { check_encoder_layer("encoder_relu", nn::Activation::relu); }
TEST_CASE("torch parity: TransformerEncoderLayer gelu, causal") { check_encoder_layer("encoder_gelu", nn::Activation::gelu); }

TEST_CASE("torch parity: TransformerDecoderLayer with a causal tgt mask and a memory mask") {
  const nn::Checkpoint ckpt = load_fixture("decoder");
  nn::TransformerConfig c;
  c.d = meta_int(ckpt, "d"), c.heads = meta_int(ckpt, "heads"), c.ff = meta_int(ckpt, "ff");
  c.dropout = 0, c.activation = nn::activation_from_name(ckpt.metadata.at("activation"));
  ag::Rng rng(3);
  nn::TransformerDecoderLayer<float> layer(c, rng);
  layer.eval();
  copy_parameters(ckpt, layer);
  std::map<std::string, F> in = load_inputs(ckpt);
  REQUIRE(same_mask(fixture_mask(ckpt, "tgt_mask"), causal_pattern(in.at("x").dim(1))));
  nn::AttentionMasks self_masks, memory_masks;
  self_masks.causal = true;
  const ag::Mask memory_mask = fixture_mask(ckpt, "memory_mask");
  memory_masks.attn_mask = &memory_mask;
  check_forward_backward(ckpt, layer, layer.forward(in.at("x"), in.at("memory"), self_masks, memory_masks), in);
}

TEST_CASE("torch parity: Conv1d kernel 4, stride 2, padding 1") {
  const nn::Checkpoint ckpt = load_fixture("conv1d");
  ag::Rng rng(4);
  nn::Conv1d<float> conv(meta_int(ckpt, "in_channels"), meta_int(ckpt, "out_channels"), meta_int(ckpt, "kernel"), rng,
                         meta_int(ckpt, "stride"), meta_int(ckpt, "padding"));
  copy_parameters(ckpt, conv);
  std::map<std::string, F> in = load_inputs(ckpt);
  check_forward_backward(ckpt, conv, conv.forward(in.at("x")), in);
}

TEST_CASE("torch parity: PointNet (Linear-ReLU stack and max over points)") {
  const nn::Checkpoint ckpt = load_fixture("pointnet");
  ag::Rng rng(5);
  nn::PointNet<float> pointnet(meta_int(ckpt, "in"), meta_int(ckpt, "width"), int(meta_int(ckpt, "depth")), rng);
  copy_parameters(ckpt, pointnet);
  std::map<std::string, F> in = load_inputs(ckpt);
  check_forward_backward(ckpt, pointnet, pointnet.forward(in.at("x")), in);
}

TEST_CASE("torch parity: Adam, two steps with L2 weight decay") { check_adam("adam", false); }
TEST_CASE("torch parity: AdamW, two steps with decoupled weight decay") { check_adam("adamw", true); }
