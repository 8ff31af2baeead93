// A deliberate data race in an OpenMP loop (every iteration adds to one unguarded counter). Under
// -DMESHRET_TSAN=ON ctest requires ThreadSanitizer to report it: a TSan build that finds nothing
// in the suite means something only if it finds this.
#include <omp.h>

#include <cstdio>

int main() {
  long counter = 0;
#pragma omp parallel for num_threads(2)
  for (int i = 0; i < 100000; ++i) counter += i;  // the race: no reduction, no atomic
  std::printf("counter %ld\n", counter);
  return 0;
}
