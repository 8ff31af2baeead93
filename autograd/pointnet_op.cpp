// ag::block_pointnet (see ops.h): the blocks of nn/block_pointnet.h as one op.
//
// Why fused: composed of linear, relu, max, concat and layer_norm, a block writes and reads back
// about ten tensors as large as its input. The DMI encoders' per-sensor nets run over every pair
// of every frame (about 170,000 points a `paper` window) at widths 8 to 16, so that traffic and
// the ops' own overhead, not arithmetic, decided their time. Here a chunk of whole sets goes
// through every block while it is in cache. With `recompute` the backward computes the chunk's
// forward again instead of keeping it, and the op keeps nothing but its inputs.
#include <algorithm>
#include <cmath>
#include <memory>
#include <type_traits>

#include <Eigen/Core>

#include "autograd/ops.h"
#include "autograd/parallel.h"

namespace ag {
namespace {

template <typename T>
using MatR = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename T>
using Mat = Eigen::Map<MatR<T>>;
template <typename T>
using ConstMat = Eigen::Map<const MatR<T>>;
template <typename T>
using Row = Eigen::Map<Eigen::Matrix<T, 1, Eigen::Dynamic>>;

// The released code's LayerNorm epsilon, as ag::layer_norm's default.
constexpr double kNormEps = 1e-5;
// A chunk holds whole sets, about this many points: small enough to stay in cache at width 16,
// large enough that each product is one efficient GEMM.
constexpr int64_t kChunkPoints = 256;
// The chunks are split into this many fixed ranges; each range's weight gradients are summed
// on their own and the ranges added in order, so results do not depend on the thread count.
constexpr int64_t kRanges = 16;

// One block's weights: first (A, a), second (B, b), third (C, c) and mix (M, m; none in the last
// block), each [out, in] and [out]; gradients alike, in the same order.
template <typename T>
struct BlockWeights {
  int64_t in = 0, w = 0;
  bool last = false;
  T* p[8] = {};  // A, a, B, b, C, c, M, m
};

int64_t block_size(int64_t in, int64_t w, bool last, int part) {
  const int64_t sizes[8] = {w * in, w, w * w, w, w * w, w, last ? 0 : 4 * w * w, last ? 0 : 2 * w};
  return sizes[part];
}

// What a chunk's forward leaves for its backward, per block.
template <typename T>
struct Tape {
  std::vector<T> local, second;  // [R, w]: relu(A x + a), relu(B local + b)
  std::vector<int32_t> winner;   // [sets, w]: the point that won each max, -1 in an empty set
  std::vector<T> both;           // [R, 2w]: [global, local]
  std::vector<T> xhat, rstd;     // normalised (rows [R, 2w]; the last block [sets, w]) and 1/std
  std::vector<T> out;            // relu(xhat): the next block's input
};
template <typename T>
using ChunkTape = std::vector<Tape<T>>;  // one per block

// Scratch of a chunk's forward and backward, kept from chunk to chunk so that nothing is
// allocated or zero-filled twice.
template <typename T>
struct Workspace {
  ChunkTape<T> tape;  // when the forward is computed again
  std::vector<T> third, global, mixed;
  std::vector<T> out, d_out, d_in, d_global, d_local, d_third, d_mixed;
  std::vector<T> d_both, d_second;
};

// The sum of f(j) over j < D in 16 interleaved partial sums. One running sum is a chain of
// dependent additions that the compiler may not reorder (no -ffast-math), so it stays scalar;
// these vectorise, and their order depends on j alone, not on where the buffer lies.
template <typename T, typename F>
T lane_sum(int64_t D, F f) {
  constexpr int64_t kLanes = 16;
  T lane[kLanes] = {};
  int64_t j = 0;
  for (; j + kLanes <= D; j += kLanes)
    for (int64_t l = 0; l < kLanes; ++l) lane[l] += f(j + l);
  for (int64_t l = 0; j + l < D; ++l) lane[l] += f(j + l);
  T total = 0;
  for (int64_t l = 0; l < kLanes; ++l) total += lane[l];
  return total;
}

// The variance's divisor over D values: D (LayerNorm's), or D - 1 with `unbiased` (the released
// code's PointNet norm, which calls torch's var()).
inline int64_t variance_divisor(int64_t D, bool unbiased) { return unbiased ? D - 1 : D; }

// Normalises each row of x [rows, D] into xhat, without scale or shift. The rows are short (16
// wide in the per-sensor nets), so the square roots and divisions are taken over all rows in
// one loop, where they vectorise, instead of one dependent chain per row.
template <typename T>
void normalise_rows(const T* x, int64_t rows, int64_t D, bool unbiased, T* xhat, T* rstd) {
  std::vector<T> mean(rows);
  const T divisor = T(variance_divisor(D, unbiased));
  for (int64_t r = 0; r < rows; ++r) {
    const T* xr = x + r * D;
    const T mu = lane_sum<T>(D, [xr](int64_t j) { return xr[j]; }) / T(D);
    mean[r] = mu;
    rstd[r] = lane_sum<T>(D, [xr, mu](int64_t j) { return (xr[j] - mu) * (xr[j] - mu); }) / divisor + T(kNormEps);
  }
  for (int64_t r = 0; r < rows; ++r) rstd[r] = T(1) / std::sqrt(rstd[r]);
  for (int64_t r = 0; r < rows; ++r) {
    const T mu = mean[r], scale = rstd[r];
    for (int64_t j = 0; j < D; ++j) xhat[r * D + j] = (x[r * D + j] - mu) * scale;
  }
}

// d(relu(norm(x))) for rows: dx = rstd (dn - mean(dn) - xhat sum(dn xhat) / n), dn = g where
// xhat > 0 and n the variance's divisor (D, or D - 1 unbiased).
// dn is written out before it is summed: GCC 12 at -O3 -march=native miscompiles lane_sum over
// the masked term itself (wrong sums from 16 columns up; clang and -O1 are right), which the
// gradient checks of block_pointnet at widths 16 and 32 catch.
template <typename T>
void relu_norm_backward(const T* g, const T* xhat, const T* rstd, int64_t rows, int64_t D, bool unbiased, T* dx) {
  std::vector<T> dn(D);
  const T divisor = T(variance_divisor(D, unbiased));
  for (int64_t r = 0; r < rows; ++r) {
    const T *gr = g + r * D, *hr = xhat + r * D;
    for (int64_t j = 0; j < D; ++j) dn[j] = hr[j] > 0 ? gr[j] : T(0);
    const T mean_dn = lane_sum<T>(D, [&dn](int64_t j) { return dn[j]; }) / T(D);
    const T mean_dnh = lane_sum<T>(D, [&dn, hr](int64_t j) { return dn[j] * hr[j]; }) / divisor;
    for (int64_t j = 0; j < D; ++j) dx[r * D + j] = rstd[r] * (dn[j] - mean_dn - hr[j] * mean_dnh);
  }
}

// The three products of a layer y = x W^T + b (x [R, I], W [O, I]) and of its backward. Where
// the width they run along is one of with_width's (the per-sensor nets, the first blocks of the
// others), they go row by row through Eigen's fixed-size arrays, which Eigen vectorises itself:
// through Eigen's GEMM, each such product of a 256-row chunk spent about ten times its
// arithmetic in packing and dispatch, and the compiler does not vectorise the plain loops here
// (short runtime trip counts; the build turns its SLP pass off, see CMakeLists.txt). Wider
// layers go through the GEMM. Either way every element is summed in a fixed order, whatever the
// buffer's address or the thread.
constexpr int64_t kNarrow = 64;  // the widest of with_width's

// Calls f(std::integral_constant<int, n>{}) when n is one of the widths compiled for.
template <typename F>
bool with_width(int64_t n, F&& f) {
  switch (n) {
    case 4: return f(std::integral_constant<int, 4>{}), true;
    case 8: return f(std::integral_constant<int, 8>{}), true;
    case 16: return f(std::integral_constant<int, 16>{}), true;
    case 24: return f(std::integral_constant<int, 24>{}), true;
    case 26: return f(std::integral_constant<int, 26>{}), true;  // the per-sensor input as released
    case 32: return f(std::integral_constant<int, 32>{}), true;
    case 64: return f(std::integral_constant<int, 64>{}), true;
    default: return false;
  }
}

template <typename T, int N>
using Vec = Eigen::Array<T, N, 1>;
template <typename T, int N>
Eigen::Map<const Vec<T, N>> vec(const T* p) {
  return Eigen::Map<const Vec<T, N>>(p);
}
template <typename T, int N>
Eigen::Map<Vec<T, N>> vec(T* p) {
  return Eigen::Map<Vec<T, N>>(p);
}

// Four rows of a product at once: row k's sum is init + sum over c < count of a[k * stride + c]
// * rows[c], each summed in c order as a one-row loop would, while each of rows' rows is loaded
// once for the four. (affine and input_grad use it from 16 lanes, see affine.)
template <typename T, int N>
void four_rows(const T* a, int64_t stride, int64_t count, const T* rows, const Vec<T, N>& init, Vec<T, N> out[4]) {
  Vec<T, N> a0 = init, a1 = init, a2 = init, a3 = init;
  for (int64_t c = 0; c < count; ++c) {
    const Vec<T, N> w = vec<T, N>(rows + c * N);
    a0 += a[c] * w;
    a1 += a[stride + c] * w;
    a2 += a[2 * stride + c] * w;
    a3 += a[3 * stride + c] * w;
  }
  out[0] = a0, out[1] = a1, out[2] = a2, out[3] = a3;
}

// y [R, O] = x W^T + b.
template <typename T>
void affine(const T* x, const T* W, const T* b, int64_t R, int64_t I, int64_t O, T* y) {
  const bool done = I <= kNarrow && with_width(O, [&](auto width) {
    constexpr int N = decltype(width)::value;
    T wt[kNarrow * N];  // W^T [I, O]: each input scales one contiguous row of it
    for (int64_t o = 0; o < N; ++o)
      for (int64_t i = 0; i < I; ++i) wt[i * N + o] = W[o * I + i];
    // Four rows at a time share each load of a row of W^T; each row still sums its inputs in
    // order, so the result is the row-by-row loop's to the bit. Only from 16 lanes: there GCC
    // fuses the one-row loop's multiply-adds as it does these, while below it rounds each product
    // apart, so blocking the narrow widths would change every result's last bits (it was measured:
    // the training log differs from the first step) for a further 5 % of a training step.
    int64_t r = 0;
    for (; N >= 16 && r + 4 <= R; r += 4) {
      Vec<T, N> acc[4];
      four_rows<T, N>(x + r * I, I, I, wt, vec<T, N>(b), acc);
      for (int k = 0; k < 4; ++k) vec<T, N>(y + (r + k) * N) = acc[k];
    }
    for (; r < R; ++r) {
      Vec<T, N> acc = vec<T, N>(b);
      for (int64_t i = 0; i < I; ++i) acc += x[r * I + i] * vec<T, N>(wt + i * N);
      vec<T, N>(y + r * N) = acc;
    }
  });
  if (done) return;
  Mat<T> out(y, R, O);
  out.noalias() = ConstMat<T>(x, R, I) * ConstMat<T>(W, O, I).transpose();
  out.rowwise() += Row<T>(const_cast<T*>(b), O);
}

// gW [O, I] += dy^T x (dy [R, O]).
template <typename T>
void add_weight_grad(const T* dy, const T* x, int64_t R, int64_t I, int64_t O, T* gW) {
  const bool done = with_width(I, [&](auto width) {
    constexpr int N = decltype(width)::value;
    // Four outputs at a time share each pass over x (one load of each row feeds four sums);
    // each output still sums the rows in order, as the one-output loop does (from 16 lanes, as
    // affine's).
    int64_t o = 0;
    for (; N >= 16 && o + 4 <= O; o += 4) {
      Vec<T, N> a0 = vec<T, N>(gW + o * N), a1 = vec<T, N>(gW + (o + 1) * N), a2 = vec<T, N>(gW + (o + 2) * N),
                a3 = vec<T, N>(gW + (o + 3) * N);
      for (int64_t r = 0; r < R; ++r) {
        const Vec<T, N> xr = vec<T, N>(x + r * N);
        const T* d = dy + r * O + o;
        a0 += d[0] * xr;
        a1 += d[1] * xr;
        a2 += d[2] * xr;
        a3 += d[3] * xr;
      }
      vec<T, N>(gW + o * N) = a0;
      vec<T, N>(gW + (o + 1) * N) = a1;
      vec<T, N>(gW + (o + 2) * N) = a2;
      vec<T, N>(gW + (o + 3) * N) = a3;
    }
    for (; o < O; ++o) {
      Vec<T, N> acc = vec<T, N>(gW + o * N);
      for (int64_t r = 0; r < R; ++r) acc += dy[r * O + o] * vec<T, N>(x + r * N);
      vec<T, N>(gW + o * N) = acc;
    }
  });
  if (!done) Mat<T>(gW, O, I).noalias() += ConstMat<T>(dy, R, O).transpose() * ConstMat<T>(x, R, I);
}

// dx [R, I] = (or += with `accumulate`) dy W.
template <typename T>
void input_grad(const T* dy, const T* W, int64_t R, int64_t I, int64_t O, T* dx, bool accumulate) {
  const bool done = O <= 4 * kNarrow && with_width(I, [&](auto width) {
    constexpr int N = decltype(width)::value;
    const auto store = [&](int64_t r, const Vec<T, N>& acc) {
      if (accumulate)
        vec<T, N>(dx + r * N) += acc;
      else
        vec<T, N>(dx + r * N) = acc;
    };
    // Four rows at a time (four_rows; from 16 lanes, as affine's).
    int64_t r = 0;
    for (; N >= 16 && r + 4 <= R; r += 4) {
      Vec<T, N> acc[4];
      four_rows<T, N>(dy + r * O, O, O, W, Vec<T, N>::Zero(), acc);
      for (int k = 0; k < 4; ++k) store(r + k, acc[k]);
    }
    for (; r < R; ++r) {
      Vec<T, N> acc = Vec<T, N>::Zero();
      for (int64_t o = 0; o < O; ++o) acc += dy[r * O + o] * vec<T, N>(W + o * N);
      store(r, acc);
    }
  });
  if (done) return;
  Mat<T> out(dx, R, I);
  if (accumulate)
    out.noalias() += ConstMat<T>(dy, R, O) * ConstMat<T>(W, O, I);
  else
    out.noalias() = ConstMat<T>(dy, R, O) * ConstMat<T>(W, O, I);
}

// into[j] += sum over rows of x[r, j], row after row: Eigen's colwise().sum() would vectorise
// from the first aligned address, and so round differently wherever the buffer happens to lie.
template <typename T>
void add_row_sums(const T* x, int64_t rows, int64_t D, T* into) {
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t j = 0; j < D; ++j) into[j] += x[r * D + j];
}

template <typename T>
void relu_in_place(std::vector<T>& v) {
  for (T& x : v) x = std::max(x, T(0));
}

template <typename T>
class BlockPointNetRun {
 public:
  BlockPointNetRun(int64_t P, int64_t in, std::vector<BlockWeights<T>> blocks, const uint8_t* valid, bool unbiased)
      : P_(P), in_(in), blocks_(std::move(blocks)), valid_(valid), unbiased_(unbiased) {}

  // The forward of `sets` sets from x [sets * P, in]; out [sets, w_last].
  void forward(const T* x, int64_t first_set, int64_t sets, ChunkTape<T>& tape, Workspace<T>& ws, T* out) const {
    const int64_t R = sets * P_;
    tape.resize(blocks_.size());
    const T* input = x;
    int64_t width_in = in_;
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const BlockWeights<T>& b = blocks_[k];
      Tape<T>& t = tape[k];
      const int64_t w = b.w;
      std::vector<T>&third = ws.third, &global = ws.global;
      t.local.resize(R * w), t.second.resize(R * w), third.resize(R * w);
      affine(input, b.p[0], b.p[1], R, width_in, w, t.local.data());
      relu_in_place(t.local);
      affine(t.local.data(), b.p[2], b.p[3], R, w, w, t.second.data());
      relu_in_place(t.second);
      affine(t.second.data(), b.p[4], b.p[5], R, w, w, third.data());
      global.assign(sets * w, T(0));
      t.winner.assign(sets * w, -1);
      // The max-pool: the first valid point's row, then every later valid point's where larger
      // (so the first of equal maxima wins, as ag::max).
      for (int64_t s = 0; s < sets; ++s) {
        const uint8_t* set_valid = valid_ ? valid_ + (first_set + s) * P_ : nullptr;
        int64_t p = 0;
        while (set_valid && p < P_ && !set_valid[p]) ++p;
        if (p == P_) continue;  // no valid point: zeros, and no winner
        T* g = global.data() + s * w;
        int32_t* win = t.winner.data() + s * w;
        std::copy_n(third.data() + (s * P_ + p) * w, w, g);
        std::fill_n(win, w, int32_t(p));
        for (++p; p < P_; ++p) {
          if (set_valid && !set_valid[p]) continue;
          const T* h = third.data() + (s * P_ + p) * w;
          for (int64_t j = 0; j < w; ++j) {
            const bool larger = h[j] > g[j];
            g[j] = larger ? h[j] : g[j];
            win[j] = larger ? int32_t(p) : win[j];
          }
        }
      }
      if (b.last) {
        t.xhat.resize(sets * w), t.rstd.resize(sets);
        normalise_rows(global.data(), sets, w, unbiased_, t.xhat.data(), t.rstd.data());
        for (int64_t i = 0; i < sets * w; ++i) out[i] = std::max(t.xhat[i], T(0));
        return;
      }
      const int64_t w2 = 2 * w;
      t.both.resize(R * w2);
      for (int64_t r = 0; r < R; ++r) {
        std::copy_n(global.data() + (r / P_) * w, w, t.both.data() + r * w2);
        std::copy_n(t.local.data() + r * w, w, t.both.data() + r * w2 + w);
      }
      std::vector<T>& mixed = ws.mixed;
      mixed.resize(R * w2);
      affine(t.both.data(), b.p[6], b.p[7], R, w2, w2, mixed.data());
      for (int64_t i = 0; i < R * w2; ++i) mixed[i] += t.both[i];
      t.xhat.resize(R * w2), t.rstd.resize(R);
      normalise_rows(mixed.data(), R, w2, unbiased_, t.xhat.data(), t.rstd.data());
      t.out = t.xhat;
      relu_in_place(t.out);
      input = t.out.data();
      width_in = w2;
    }
  }

  // The backward of one chunk: g [sets, w_last] upstream; accumulates the weights' gradients
  // into grads (laid out as blocks_) and, when gx is given, adds the input's gradient
  // [sets * P, in] into it. `kept`: the chunk's tape from the forward, or null to compute it
  // again.
  void backward(const T* x, int64_t first_set, int64_t sets, const ChunkTape<T>* kept, const T* g,
                std::vector<BlockWeights<T>>& grads, T* gx, Workspace<T>& ws) const {
    if (!kept) {
      ws.out.resize(sets * blocks_.back().w);
      forward(x, first_set, sets, ws.tape, ws, ws.out.data());
    }
    const ChunkTape<T>& tape = kept ? *kept : ws.tape;
    const int64_t R = sets * P_;
    for (int64_t k = int64_t(blocks_.size()) - 1; k >= 0; --k) {
      const BlockWeights<T>& b = blocks_[k];
      BlockWeights<T>& gb = grads[k];
      const Tape<T>& t = tape[k];
      const int64_t w = b.w, w2 = 2 * w;
      ws.d_global.assign(sets * w, T(0));
      ws.d_local.resize(R * w);
      if (b.last) {
        relu_norm_backward(g, t.xhat.data(), t.rstd.data(), sets, w, unbiased_, ws.d_global.data());
        std::fill(ws.d_local.begin(), ws.d_local.end(), T(0));
      } else {
        // ws.d_out: the gradient of this block's output, the next block's input.
        ws.d_mixed.resize(R * w2);
        relu_norm_backward(ws.d_out.data(), t.xhat.data(), t.rstd.data(), R, w2, unbiased_, ws.d_mixed.data());
        const T* dm = ws.d_mixed.data();
        add_weight_grad(dm, t.both.data(), R, w2, w2, gb.p[6]);
        add_row_sums(dm, R, w2, gb.p[7]);
        ws.d_both.resize(R * w2);
        input_grad(dm, b.p[6], R, w2, w2, ws.d_both.data(), false);
        for (int64_t i = 0; i < R * w2; ++i) ws.d_both[i] += dm[i];
        for (int64_t r = 0; r < R; ++r)
          for (int64_t j = 0; j < w; ++j) {
            ws.d_global[(r / P_) * w + j] += ws.d_both[r * w2 + j];
            ws.d_local[r * w + j] = ws.d_both[r * w2 + w + j];
          }
      }
      ws.d_third.assign(R * w, T(0));
      for (int64_t s = 0; s < sets; ++s)
        for (int64_t j = 0; j < w; ++j) {
          const int32_t p = t.winner[s * w + j];
          if (p >= 0) ws.d_third[(s * P_ + p) * w + j] += ws.d_global[s * w + j];
        }
      const T* dt = ws.d_third.data();
      add_weight_grad(dt, t.second.data(), R, w, w, gb.p[4]);
      add_row_sums(dt, R, w, gb.p[5]);
      ws.d_second.resize(R * w);
      input_grad(dt, b.p[4], R, w, w, ws.d_second.data(), false);
      for (int64_t i = 0; i < R * w; ++i)
        if (t.second[i] <= 0) ws.d_second[i] = 0;
      add_weight_grad(ws.d_second.data(), t.local.data(), R, w, w, gb.p[2]);
      add_row_sums(ws.d_second.data(), R, w, gb.p[3]);
      input_grad(ws.d_second.data(), b.p[2], R, w, w, ws.d_local.data(), true);
      for (int64_t i = 0; i < R * w; ++i)
        if (t.local[i] <= 0) ws.d_local[i] = 0;
      const T* input = k == 0 ? x : tape[k - 1].out.data();
      const T* dl = ws.d_local.data();
      add_weight_grad(dl, input, R, b.in, w, gb.p[0]);
      add_row_sums(dl, R, w, gb.p[1]);
      if (k == 0) {
        if (gx) input_grad(dl, b.p[0], R, b.in, w, gx, true);
        break;
      }
      ws.d_in.resize(R * b.in);
      input_grad(dl, b.p[0], R, b.in, w, ws.d_in.data(), false);
      std::swap(ws.d_in, ws.d_out);
    }
  }

 private:
  int64_t P_, in_;
  std::vector<BlockWeights<T>> blocks_;
  const uint8_t* valid_;  // [sets, P] or null (every point valid)
  bool unbiased_;         // the norms' variance divides by D - 1 (the released code's)
};

// The chunks' set ranges: chunk c holds sets [c * per, min((c + 1) * per, sets)).
struct Chunks {
  int64_t sets, per, count;
  Chunks(int64_t sets_, int64_t P) : sets(sets_), per(std::max<int64_t>(1, kChunkPoints / std::max<int64_t>(P, 1))) {
    count = (sets + per - 1) / per;
  }
  int64_t first(int64_t c) const { return c * per; }
  int64_t size(int64_t c) const { return std::min(per, sets - c * per); }
};

}  // namespace

template <typename T>
Tensor<T> block_pointnet(const Tensor<T>& points, const Mask* valid, const std::vector<PointNetBlock<T>>& blocks,
                         const PointNetOptions& options) {
  const bool recompute = options.recompute, unbiased = options.unbiased_variance;
  AG_CHECK(points.rank() >= 2, "block_pointnet: points of shape ", points.shape(), ", expected [.., P, I]");
  AG_CHECK(!blocks.empty(), "block_pointnet: needs at least one block");
  const int64_t P = points.dim(-2), I = points.dim(-1);
  AG_CHECK(P > 0, "block_pointnet: sets of no point (shape ", points.shape(), ")");
  const int64_t sets = points.numel() / (P * I);
  std::vector<int64_t> set_dims = points.shape().dims();
  set_dims.pop_back();  // [.., P]
  AG_CHECK(!valid || valid->shape == Shape(set_dims), "block_pointnet: mask of shape ", valid ? valid->shape : Shape{},
           " does not fit points ", points.shape());
  std::vector<Tensor<T>> inputs{points};
  std::vector<BlockWeights<T>> weights;
  int64_t width_in = I;
  for (size_t k = 0; k < blocks.size(); ++k) {
    const PointNetBlock<T>& b = blocks[k];
    const bool last = k + 1 == blocks.size();
    const int64_t w = b.first_weight.defined() ? b.first_weight.dim(0) : 0;
    const Tensor<T>* parts[8] = {&b.first_weight, &b.first_bias, &b.second_weight, &b.second_bias,
                                 &b.third_weight, &b.third_bias, &b.mix_weight,   &b.mix_bias};
    const std::vector<int64_t> expected[8] = {{w, width_in}, {w}, {w, w}, {w}, {w, w}, {w}, {2 * w, 2 * w}, {2 * w}};
    BlockWeights<T> bw{width_in, w, last, {}};
    for (int part = 0; part < (last ? 6 : 8); ++part) {
      AG_CHECK(parts[part]->defined() && parts[part]->shape() == Shape(expected[part]), "block_pointnet: block ", k,
               " weight ", part, " of shape ", parts[part]->defined() ? parts[part]->shape() : Shape{}, ", expected ",
               Shape(expected[part]));
      bw.p[part] = const_cast<T*>(parts[part]->data());
      inputs.push_back(*parts[part]);
    }
    AG_CHECK(!last || (!b.mix_weight.defined() && !b.mix_bias.defined()), "block_pointnet: the last block has no mix layer");
    AG_CHECK(!unbiased || w > 1, "block_pointnet: block ", k, " of width ", w,
             ": the unbiased variance needs at least two values");
    weights.push_back(bw);
    width_in = 2 * w;
  }
  const int64_t w_last = weights.back().w;
  std::vector<int64_t> out_dims(set_dims.begin(), set_dims.end() - 1);
  out_dims.push_back(w_last);
  Tensor<T> out = Tensor<T>::empty(Shape(out_dims));
  std::vector<uint8_t> mask = valid ? valid->values : std::vector<uint8_t>{};
  const Chunks chunks(sets, P);
  bool recorded = false;
  for (const Tensor<T>& t : inputs) recorded = recorded || t.requires_grad();
  recorded = recorded && grad_enabled();
  // The chunks' tapes, kept for the backward unless it is to compute them again.
  std::shared_ptr<std::vector<ChunkTape<T>>> tapes;
  if (recorded && !recompute) tapes = std::make_shared<std::vector<ChunkTape<T>>>(chunks.count);
  {
    const BlockPointNetRun<T> run(P, I, weights, valid ? mask.data() : nullptr, unbiased);
    const T* x = points.data();
    T* y = out.data();
    const int64_t ranges = std::min(kRanges, chunks.count);
    detail::parallel_for(ranges, ranges > 1 && points.numel() >= kParallelThreshold / 4, [&](int64_t q) {
      Workspace<T> ws;
      for (int64_t c = q * chunks.count / ranges; c < (q + 1) * chunks.count / ranges; ++c)
        run.forward(x + chunks.first(c) * P * I, chunks.first(c), chunks.size(c), tapes ? (*tapes)[c] : ws.tape, ws,
                    y + chunks.first(c) * w_last);
    });
  }
  record<T>(out, OpKind::block_pointnet, inputs, [P, I, weights, mask, chunks, w_last, tapes, unbiased](Node<T>& o) {
    // Input 0 is the points, then each block's weights in BlockWeights' order.
    std::vector<BlockWeights<T>> current = weights;
    size_t node = 1;
    for (BlockWeights<T>& b : current)
      for (int part = 0; part < (b.last ? 6 : 8); ++part) b.p[part] = o.inputs[node++]->value.data();
    const BlockPointNetRun<T> run(P, I, current, mask.empty() ? nullptr : mask.data(), unbiased);
    Node<T>& points_node = *o.inputs[0];
    const T* x = points_node.value.data();
    T* gx = points_node.requires_grad ? points_node.grad_data() : nullptr;
    const T* g = o.grad.data();
    // Per range: its own gradient buffers, laid out as the weights.
    int64_t total = 0;
    for (const BlockWeights<T>& b : current)
      for (int part = 0; part < 8; ++part) total += block_size(b.in, b.w, b.last, part);
    const int64_t ranges = std::min(kRanges, chunks.count);
    Storage<T> partial(ranges * total);  // from the tensor pool: no fresh pages each step
    std::fill_n(partial.data(), ranges * total, T(0));
    detail::parallel_for(ranges, ranges > 1, [&](int64_t q) {
      std::vector<BlockWeights<T>> grads = current;
      T* at = partial.data() + q * total;
      for (BlockWeights<T>& b : grads)
        for (int part = 0; part < 8; ++part) b.p[part] = at, at += block_size(b.in, b.w, b.last, part);
      Workspace<T> ws;
      for (int64_t c = q * chunks.count / ranges; c < (q + 1) * chunks.count / ranges; ++c) {
        const int64_t s0 = chunks.first(c);
        run.backward(x + s0 * P * I, s0, chunks.size(c), tapes ? &(*tapes)[c] : nullptr, g + s0 * w_last, grads,
                     gx ? gx + s0 * P * I : nullptr, ws);
      }
    });
    node = 1;
    int64_t offset = 0;
    for (const BlockWeights<T>& b : current)
      for (int part = 0; part < (b.last ? 6 : 8); ++part) {
        const int64_t size = block_size(b.in, b.w, b.last, part);
        Node<T>& weight = *o.inputs[node++];
        if (weight.requires_grad) {
          T* into = weight.grad_data();
          for (int64_t q = 0; q < ranges; ++q)
            for (int64_t i = 0; i < size; ++i) into[i] += partial.data()[q * total + offset + i];
        }
        offset += size;
      }
  });
  return out;
}

template Tensor<float> block_pointnet(const Tensor<float>&, const Mask*, const std::vector<PointNetBlock<float>>&,
                                      const PointNetOptions&);
template Tensor<double> block_pointnet(const Tensor<double>&, const Mask*, const std::vector<PointNetBlock<double>>&,
                                       const PointNetOptions&);

}  // namespace ag
