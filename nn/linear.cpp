#include "nn/linear.h"

#include "nn/init.h"

namespace nn {

template <typename T>
Linear<T>::Linear(int64_t in, int64_t out, ag::Rng& rng, bool has_bias) {
  AG_CHECK(in > 0 && out > 0, "Linear: widths must be positive, got ", in, " -> ", out);
  const double bound = kaiming_uniform_bound(in);
  weight = uniform_init<T>({out, in}, bound, rng);
  this->register_parameter("weight", &weight);
  if (has_bias) {
    bias = uniform_init<T>({out}, bound, rng);
    this->register_parameter("bias", &bias);
  }
}

template <typename T>
LayerNorm<T>::LayerNorm(int64_t d, double eps_) : eps(eps_) {
  weight = Tensor<T>::ones({d});
  bias = Tensor<T>::zeros({d});
  this->register_parameter("weight", &weight);
  this->register_parameter("bias", &bias);
}

template <typename T>
Embedding<T>::Embedding(int64_t n, int64_t d, ag::Rng& rng) {
  weight = Tensor<T>::randn({n, d}, rng);
  this->register_parameter("weight", &weight);
}

template <typename T>
Tensor<T> Embedding<T>::forward(const ag::Index& index) const {
  std::vector<int64_t> dims = index.shape.dims();
  dims.push_back(weight.dim(1));
  return ag::reshape(ag::index_select(weight, 0, ag::Index(index.values)), dims);
}

template <typename T>
Dropout<T>::Dropout(double p_, uint64_t seed) : p(p_), rng_(seed) {
  AG_CHECK(p >= 0 && p < 1, "Dropout: probability ", p, " is outside [0, 1)");
}

template <typename T>
Tensor<T> Dropout<T>::forward(const Tensor<T>& x) {
  if (!this->is_training() || p == 0) return x;
  Tensor<T> keep = Tensor<T>::empty(x.shape());
  const T scale = T(1 / (1 - p));
  for (int64_t i = 0; i < keep.numel(); ++i) keep.data()[i] = rng_.uniform() >= p ? scale : T(0);
  return ag::mul(x, keep);
}

#define NN_INSTANTIATE(T)      \
  template class Linear<T>;    \
  template class LayerNorm<T>; \
  template class Embedding<T>; \
  template class Dropout<T>;
NN_INSTANTIATE(float)
NN_INSTANTIATE(double)

}  // namespace nn
