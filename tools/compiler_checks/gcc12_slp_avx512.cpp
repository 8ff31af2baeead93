// Exits 0 when the compiler builds this right. GCC 12.2 with AVX-512 (-march=native on an
// AVX-512 machine, -O2 or -O3) stores the vector {big, big, big, 0} below as {big, big, big, big}:
// its SLP vectorizer broadcasts the first element into all four (-fno-tree-slp-vectorize, -mavx2
// or -O1 do not). The top-level CMakeLists.txt compiles and runs this at configure time and turns
// that pass off when it fails.
#include <cstdint>
#include <cstring>
#include <vector>

int main() {
  auto bytes = [](const std::vector<int64_t>& dims) {
    std::vector<uint8_t> b;
    for (int64_t d : dims) {
      const auto* p = reinterpret_cast<const uint8_t*>(&d);
      b.insert(b.end(), p, p + sizeof d);
    }
    return b;
  };
  const int64_t big = int64_t(1) << 39;
  const std::vector<uint8_t> b = bytes({big, big, big, 0});
  int64_t last = -1;
  std::memcpy(&last, b.data() + 24, sizeof last);
  return b.size() == 32 && last == 0 ? 0 : 1;
}
