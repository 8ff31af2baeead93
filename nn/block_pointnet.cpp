#include "nn/block_pointnet.h"

namespace nn {

template <typename T>
BlockPointNet<T>::BlockPointNet(int64_t in, const std::vector<int64_t>& widths, int64_t out, ag::Rng& rng,
                                ag::PointNetOptions options)
    : out_(widths.empty() ? 1 : widths.back(), out, rng), options_(options) {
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
  std::vector<ag::PointNetBlock<T>> weights;
  for (const Block& b : blocks_)
    weights.push_back({b.first->weight, b.first->bias, b.second->weight, b.second->bias, b.third->weight,
                       b.third->bias, b.mix ? b.mix->weight : Tensor<T>(), b.mix ? b.mix->bias : Tensor<T>()});
  return out_.forward(ag::block_pointnet(points, valid, weights, options_));  // the blocks in one op (autograd/pointnet_op.cpp)
}

template class BlockPointNet<float>;
template class BlockPointNet<double>;

}  // namespace nn
