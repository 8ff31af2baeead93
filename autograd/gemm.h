#pragma once
// Internal to autograd/: C (+)= op(A) op(B) on row-major matrices through Eigen's GEMM.

#include <cstdint>

namespace ag::detail {

// C [M, N] = (or += when `accumulate`) op(A) op(B), op(A) [M, K] (A stored [K, M] when ta),
// op(B) [K, N] (B stored [N, K] when tb). With `parallel`, rows of C are split over OpenMP
// threads in fixed blocks, so the result does not depend on the thread count.
template <typename T>
void gemm(T* C, const T* A, const T* B, int64_t M, int64_t N, int64_t K, bool ta, bool tb, bool accumulate,
          bool parallel);

}  // namespace ag::detail
