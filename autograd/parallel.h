#pragma once
// Internal to autograd/: the one way its loops use threads.

#include <cstdint>

namespace ag::detail {

// Runs f(i) for i in [0, n): split over OpenMP threads (static schedule: each thread writes its
// own outputs, so results do not depend on the thread count) when `parallel`, else in this
// thread without entering an OpenMP region, whose start costs about a microsecond even when it
// then runs on one thread.
template <typename F>
void parallel_for(int64_t n, bool parallel, F&& f) {
  if (parallel) {
#pragma omp parallel for schedule(static)
    for (int64_t i = 0; i < n; ++i) f(i);
  } else {
    for (int64_t i = 0; i < n; ++i) f(i);
  }
}

}  // namespace ag::detail
