#include "nn/block_pointnet.h"

#include "nn/mlp.h"

namespace nn {

namespace {

// LayerNorm over the last axis without learnt scale or shift, as the released code's.
template <typename T>
Tensor<T> plain_norm(const Tensor<T>& x) {
  const int64_t d = x.dim(-1);
  return ag::layer_norm(x, Tensor<T>::full({d}, T(1)), Tensor<T>::zeros({d}));
}

}  // namespace

template <typename T>
BlockPointNet<T>::BlockPointNet(int64_t in, const std::vector<int64_t>& widths, int64_t out, ag::Rng& rng)
    : out_(widths.empty() ? 1 : widths.back(), out, rng) {
  AG_CHECK(!widths.empty(), "BlockPointNet: needs at least one block");
  int64_t width_in = in;
  for (size_t k = 0; k < widths.size(); ++k) {
    const int64_t w = widths[k];
    const bool last = k + 1 == widths.size();
    Block b;
    b.first = std::make_unique<Linear<T>>(width_in, w, rng);
    b.second = std::make_unique<Linear<T>>(w, w, rng);
    b.third = std::make_unique<Linear<T>>(w, w, rng);
    const std::string name = "blocks." + std::to_string(k) + ".";
    this->register_module(name + "0", b.first.get());
    this->register_module(name + "1", b.second.get());
    this->register_module(name + "2", b.third.get());
    if (!last) {
      b.mix = std::make_unique<Linear<T>>(2 * w, 2 * w, rng);
      this->register_module(name + "mix", b.mix.get());
    }
    blocks_.push_back(std::move(b));
    width_in = 2 * w;
  }
  this->register_module("out", &out_);
}

template <typename T>
Tensor<T> BlockPointNet<T>::forward(const Tensor<T>& points, const ag::Mask* valid) const {
  AG_CHECK(points.rank() >= 2, "BlockPointNet: points of shape ", points.shape(), ", expected [.., P, I]");
  Tensor<T> x = points;
  for (const Block& b : blocks_) {
    const Tensor<T> local = ag::relu(b.first->forward(x));
    const Tensor<T> h = b.third->forward(ag::relu(b.second->forward(local)));
    const Tensor<T> global = valid ? masked_max_pool(h, *valid) : ag::max(h, -2);  // [.., w]
    if (!b.mix) {
      x = ag::relu(plain_norm(global));
      break;
    }
    std::vector<int64_t> one_point = global.shape().dims();
    one_point.insert(one_point.end() - 1, 1);  // [.., 1, w]
    const Tensor<T> spread = ag::add(Tensor<T>::zeros(local.shape()), ag::reshape(global, one_point));
    const Tensor<T> both = ag::concat<T>({spread, local}, -1);  // [.., P, 2w]
    x = ag::relu(plain_norm(ag::add(both, b.mix->forward(both))));
  }
  return out_.forward(x);
}

template class BlockPointNet<float>;
template class BlockPointNet<double>;

}  // namespace nn
