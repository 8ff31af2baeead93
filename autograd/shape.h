#pragma once
// Shapes of dense row-major tensors (rank 0 to 6) and numpy-style broadcasting.

#include <array>
#include <cstdint>
#include <initializer_list>
#include <ostream>
#include <vector>

namespace ag {

inline constexpr int kMaxRank = 6;

class Shape {
 public:
  Shape() = default;
  Shape(std::initializer_list<int64_t> dims);
  explicit Shape(const std::vector<int64_t>& dims);

  int rank() const { return rank_; }
  int64_t operator[](int axis) const { return dims_[axis]; }
  int64_t& operator[](int axis) { return dims_[axis]; }
  int64_t numel() const {  // inline: every op and loop asks for it
    int64_t n = 1;
    for (int i = 0; i < rank_; ++i) n *= dims_[i];
    return n;
  }
  std::vector<int64_t> dims() const { return {dims_.begin(), dims_.begin() + rank_}; }
  // Row-major strides in elements (the last axis has stride 1).
  std::array<int64_t, kMaxRank> strides() const;
  // A negative axis counts from the end (-1 is the last); fails with `op` in the message.
  int normalize_axis(int axis, const char* op) const;

  bool operator==(const Shape& other) const;
  bool operator!=(const Shape& other) const { return !(*this == other); }

 private:
  std::array<int64_t, kMaxRank> dims_{};
  int rank_ = 0;
};

std::ostream& operator<<(std::ostream& os, const Shape& s);

// The numpy broadcast of two shapes; fails naming `op` and both shapes when they don't broadcast.
Shape broadcast_shapes(const Shape& a, const Shape& b, const char* op);

// Strides that read `in` as if it had shape `out` (0 on broadcast axes), aligned to out's rank.
std::array<int64_t, kMaxRank> broadcast_strides(const Shape& in, const Shape& out);

}  // namespace ag
