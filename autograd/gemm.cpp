// The one GEMM entry point of autograd/ (matmul and linear), over Eigen's matrix product.
#include "autograd/gemm.h"

#include <Eigen/Core>

namespace ag::detail {
namespace {

template <typename T>
using MatR = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Rows of C computed by one task. Fixed (not derived from the thread count), so that every row
// is computed by the same sequence of operations whatever the number of threads.
constexpr int64_t kRowsPerTask = 128;

}  // namespace

template <typename T>
void gemm(T* C, const T* A, const T* B, int64_t M, int64_t N, int64_t K, bool ta, bool tb, bool accumulate,
          bool parallel) {
  using Map = Eigen::Map<MatR<T>>;
  using ConstMap = Eigen::Map<const MatR<T>>;
  Map c(C, M, N);
  ConstMap a(A, ta ? K : M, ta ? M : K), b(B, tb ? N : K, tb ? K : N);
  auto rows = [&](int64_t r0, int64_t n) {
    auto block = c.middleRows(r0, n);
    if (!accumulate) block.setZero();
    if (ta && tb)
      block.noalias() += a.middleCols(r0, n).transpose() * b.transpose();
    else if (ta)
      block.noalias() += a.middleCols(r0, n).transpose() * b;
    else if (tb)
      block.noalias() += a.middleRows(r0, n) * b.transpose();
    else
      block.noalias() += a.middleRows(r0, n) * b;
  };
  const int64_t tasks = (M + kRowsPerTask - 1) / kRowsPerTask;
  if (!parallel || tasks < 2 || M * N * K < (int64_t(1) << 18)) {
    if (M > 0) rows(0, M);
    return;
  }
#pragma omp parallel for schedule(static)
  for (int64_t t = 0; t < tasks; ++t) rows(t * kRowsPerTask, std::min(kRowsPerTask, M - t * kRowsPerTask));
}

template void gemm<float>(float*, const float*, const float*, int64_t, int64_t, int64_t, bool, bool, bool, bool);
template void gemm<double>(double*, const double*, const double*, int64_t, int64_t, int64_t, bool, bool, bool, bool);

}  // namespace ag::detail
