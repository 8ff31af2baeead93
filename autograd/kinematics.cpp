// Forward kinematics, skinning, 3x3 solves and axis-angle rotations as single ops with
// hand-written backwards.
#include "autograd/kinematics.h"

#include <Eigen/Dense>
#include <cmath>

#include "autograd/parallel.h"
#include "autograd/storage.h"

namespace ag {
namespace {

template <typename T>
using M3 = Eigen::Matrix<T, 3, 3, Eigen::RowMajor>;
template <typename T>
using V3 = Eigen::Matrix<T, 3, 1>;
// A row-major [3, 4] block: rotation in columns 0..2, position in column 3.
template <typename T>
using M34 = Eigen::Matrix<T, 3, 4, Eigen::RowMajor>;

// The number of leading entries of `shape` before its last `trailing` axes, after checking that
// those axes are `want`.
int64_t leading(const Shape& shape, const std::vector<int64_t>& want, const char* op, const char* what) {
  const int r = shape.rank(), t = int(want.size());
  bool ok = r >= t;
  for (int i = 0; ok && i < t; ++i) ok = shape[r - t + i] == want[i];
  if (!ok) {
    std::string w = "[..";
    for (int64_t d : want) w += ", " + std::to_string(d);
    fail(op, ": ", what, " has shape ", shape, ", expected ", w, "]");
  }
  int64_t n = 1;
  for (int i = 0; i < r - t; ++i) n *= shape[i];
  return n;
}

// Whether a 3x3 matrix with determinant `det` is safely invertible: the determinant is not
// negligible against the cube of its largest entry.
template <typename Derived>
bool invertible(const Eigen::MatrixBase<Derived>& a, typename Derived::Scalar det) {
  using T = typename Derived::Scalar;
  const T m = a.cwiseAbs().maxCoeff();
  return std::abs(det) > T(1e-12) * std::max(T(1), m * m * m);
}

// The pairs of relative_in_frame are cut into this many fixed ranges for the threads.
constexpr int64_t kPairRanges = 16;

// The cross-product matrix [v]x, with [v]x u = v x u.
template <typename T>
M3<T> skew(const V3<T>& v) {
  M3<T> m;
  m << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return m;
}

// The scalar factors of Rodrigues' formula and of its derivative, as functions of theta^2:
// a = sin(theta) / theta, b = (1 - cos(theta)) / theta^2 and a'(theta) / theta, b'(theta) / theta.
// Below theta = 1 the closed forms lose digits to cancellation (b'/theta is a difference of
// O(1) terms that is O(theta^4) times smaller), so there the even power series are summed:
//   a = sum_n (-theta^2)^n / (2n+1)!,           b = sum_n (-theta^2)^n / (2n+2)!,
//   a'/theta = -sum_{n>=1} 2n (-theta^2)^(n-1) / (2n+1)!,   b'/theta = the same over (2n+2)!.
// Eleven terms leave a truncation error below 1/23! at theta = 1. Always in double, so that
// float inputs get correctly rounded factors.
struct RodriguesFactors {
  double a, b, da_over_theta, db_over_theta;
};
RodriguesFactors rodrigues_factors(double theta2) {
  if (theta2 >= 1) {
    const double t = std::sqrt(theta2), s = std::sin(t), c = std::cos(t);
    return {s / t, (1 - c) / theta2, (t * c - s) / (theta2 * t), (t * s - 2 * (1 - c)) / (theta2 * theta2)};
  }
  RodriguesFactors f{0, 0, 0, 0};
  double power = 1, previous = 0;      // (-theta^2)^n and (-theta^2)^(n-1)
  double inv_odd = 1, inv_even = 0.5;  // 1 / (2n+1)! and 1 / (2n+2)!
  for (int n = 0; n <= 10; ++n) {
    f.a += power * inv_odd;
    f.b += power * inv_even;
    f.da_over_theta -= 2 * n * previous * inv_odd;
    f.db_over_theta -= 2 * n * previous * inv_even;
    previous = power;
    power *= -theta2;
    inv_odd /= double((2 * n + 2) * (2 * n + 3));
    inv_even /= double((2 * n + 3) * (2 * n + 4));
  }
  return f;
}

}  // namespace

template <typename T>
Tensor<T> forward_kinematics(const Tensor<T>& local, const Tensor<T>& offsets, const Tensor<T>& root,
                             const std::vector<int>& parents) {
  const int64_t J = int64_t(parents.size());
  const int64_t N = leading(local.shape(), {J, 3, 3}, "forward_kinematics", "local");
  AG_CHECK(offsets.shape() == Shape({J, 3}), "forward_kinematics: offsets of shape ", offsets.shape(), ", expected [",
           J, ", 3]");
  AG_CHECK(leading(root.shape(), {3}, "forward_kinematics", "root") == N && root.rank() == local.rank() - 2,
           "forward_kinematics: root of shape ", root.shape(), " does not match local ", local.shape());
  for (int64_t j = 0; j < J; ++j)
    AG_CHECK(parents[j] < j && (parents[j] >= 0 || j == 0), "forward_kinematics: joint ", j, " has parent ", parents[j],
             " (parents must come first, and only joint 0 is the root)");
  std::vector<int64_t> dims = local.shape().dims();
  dims.back() = 4;
  Tensor<T> out = Tensor<T>::empty(Shape(dims));
  const T *pl = local.data(), *po = offsets.data(), *pr = root.data();
  T* py = out.data();
  detail::parallel_for(N, N * J >= 4096, [&](int64_t n) {
    for (int64_t j = 0; j < J; ++j) {
      Eigen::Map<const M3<T>> R(pl + (n * J + j) * 9);
      Eigen::Map<M34<T>> G(py + (n * J + j) * 12);
      if (parents[j] < 0) {
        G.template leftCols<3>() = R;
        G.col(3) = Eigen::Map<const V3<T>>(pr + n * 3);
      } else {
        Eigen::Map<const M34<T>> Gp(py + (n * J + parents[j]) * 12);
        G.template leftCols<3>() = Gp.template leftCols<3>() * R;
        G.col(3) = Gp.col(3) + Gp.template leftCols<3>() * Eigen::Map<const V3<T>>(po + j * 3);
      }
    }
  });
  // Backward, children before parents, with dG_j and dx_j accumulated from the upstream
  // gradient and from the children:
  //   dR_j = G_p^T dG_j,  dG_p += dG_j R_j^T + dx_j o_j^T,  do_j += G_p^T dx_j,  dx_p += dx_j.
  record<T>(out, OpKind::forward_kinematics, {&local, &offsets, &root}, [N, J, parents](Node<T>& o) {
    Node<T>&nl = *o.inputs[0], &no = *o.inputs[1], &nr = *o.inputs[2];
    const T *pl = nl.value.data(), *po = no.value.data(), *py = o.value.data(), *g = o.grad.data();
    T* gl = nl.requires_grad ? nl.grad_data() : nullptr;
    T* gr = nr.requires_grad ? nr.grad_data() : nullptr;
    // Offsets are shared by all N chains: per-chain contributions are summed in order afterwards.
    std::vector<T> goff(no.requires_grad ? N * J * 3 : 0, T(0));
    detail::parallel_for(N, N * J >= 4096, [&](int64_t n) {
      std::vector<T> acc(g + n * J * 12, g + (n + 1) * J * 12);  // dG | dx per joint
      for (int64_t j = J - 1; j >= 0; --j) {
        Eigen::Map<M34<T>> dG(acc.data() + j * 12);
        const int p = parents[j];
        if (p < 0) {
          if (gl) Eigen::Map<M3<T>>(gl + (n * J + j) * 9) += dG.template leftCols<3>();
          if (gr) Eigen::Map<V3<T>>(gr + n * 3) += dG.col(3);
          continue;
        }
        Eigen::Map<const M3<T>> R(pl + (n * J + j) * 9);
        Eigen::Map<const M34<T>> Gp(py + (n * J + p) * 12);
        Eigen::Map<const V3<T>> off(po + j * 3);
        Eigen::Map<M34<T>> dGp(acc.data() + p * 12);
        if (gl)
          Eigen::Map<M3<T>>(gl + (n * J + j) * 9) += Gp.template leftCols<3>().transpose() * dG.template leftCols<3>();
        if (!goff.empty())
          Eigen::Map<V3<T>>(goff.data() + (n * J + j) * 3) += Gp.template leftCols<3>().transpose() * dG.col(3);
        dGp.template leftCols<3>() += dG.template leftCols<3>() * R.transpose() + dG.col(3) * off.transpose();
        dGp.col(3) += dG.col(3);
      }
    });
    if (!goff.empty()) {
      T* go = no.grad_data();
      for (int64_t n = 0; n < N; ++n)
        for (int64_t k = 0; k < J * 3; ++k) go[k] += goff[n * J * 3 + k];
    }
  });
  return out;
}

template <typename T>
Tensor<T> skin(const Tensor<T>& transforms, const Tensor<T>& rest_points, const Tensor<T>& rest_joints,
               const Index& joints, const Tensor<T>& weights, bool directions) {
  AG_CHECK(rest_joints.rank() == 2 && rest_joints.dim(1) == 3, "skin: rest_joints of shape ", rest_joints.shape(),
           ", expected [J, 3]");
  const int64_t J = rest_joints.dim(0);
  const int64_t N = leading(transforms.shape(), {J, 3, 4}, "skin", "transforms");
  AG_CHECK(rest_points.rank() == 2 && rest_points.dim(1) == 3, "skin: rest_points of shape ", rest_points.shape(),
           ", expected [P, 3]");
  const int64_t P = rest_points.dim(0);
  AG_CHECK(joints.shape.rank() == 2 && joints.shape[0] == P && weights.shape() == joints.shape, "skin: joints ",
           joints.shape, " and weights ", weights.shape(), " must both be [", P, ", W]");
  const int64_t W = joints.shape[1];
  for (size_t i = 0; i < joints.values.size(); ++i)
    AG_CHECK(joints.values[i] >= 0 && joints.values[i] < J, "skin: joint index ", joints.values[i], " of point ",
             int64_t(i) / W, " is out of range for ", J, " joints");
  std::vector<int64_t> dims = transforms.shape().dims();
  dims.resize(dims.size() - 3);
  dims.push_back(P);
  dims.push_back(3);
  Tensor<T> out = Tensor<T>::zeros(Shape(dims));
  const T *pt = transforms.data(), *px = rest_points.data(), *pj = rest_joints.data(), *pw = weights.data();
  const int64_t* idx = joints.values.data();
  T* py = out.data();
  // The point a transform acts on: x - r_j for points, x for directions.
  auto local_point = [=](int64_t p, int64_t j) {
    V3<T> x = Eigen::Map<const V3<T>>(px + p * 3);
    if (!directions) x -= Eigen::Map<const V3<T>>(pj + j * 3);
    return x;
  };
  detail::parallel_for(N, N * P * W >= 32768, [&](int64_t n) {
    for (int64_t p = 0; p < P; ++p) {
      Eigen::Map<V3<T>> y(py + (n * P + p) * 3);
      for (int64_t k = 0; k < W; ++k) {
        const T w = pw[p * W + k];
        if (w == T(0)) continue;
        const int64_t j = idx[p * W + k];
        Eigen::Map<const M34<T>> G(pt + (n * J + j) * 12);
        y += w * (G.template leftCols<3>() * local_point(p, j));
        if (!directions) y += w * G.col(3);
      }
    }
  });
  // dR_j += w g (x - r_j)^T, dt_j += w g, dx_p += w R_j^T g, dr_j -= w R_j^T g (points),
  // dw_pk = g . (R_j (x - r_j) + t_j).
  record<T>(out, OpKind::skin, {&transforms, &rest_points, &rest_joints, &weights},
            [N, J, P, W, idx = joints.values, directions](Node<T>& o) {
              Node<T>&nt = *o.inputs[0], &nx = *o.inputs[1], &nj = *o.inputs[2], &nw = *o.inputs[3];
              const T *pt = nt.value.data(), *px = nx.value.data(), *pj = nj.value.data(), *pw = nw.value.data();
              const T* g = o.grad.data();
              T* gt = nt.requires_grad ? nt.grad_data() : nullptr;
              T* gx = nx.requires_grad ? nx.grad_data() : nullptr;
              T* gj = nj.requires_grad ? nj.grad_data() : nullptr;
              T* gw = nw.requires_grad ? nw.grad_data() : nullptr;
              // Transform gradients are per chain n (parallel); the shared rest data is summed in order.
              detail::parallel_for(N, gt && N * P * W >= 32768, [&](int64_t n) {
                if (!gt) return;
                for (int64_t p = 0; p < P; ++p) {
                  Eigen::Map<const V3<T>> gp(g + (n * P + p) * 3);
                  for (int64_t k = 0; k < W; ++k) {
                    const T w = pw[p * W + k];
                    const int64_t j = idx[p * W + k];
                    V3<T> x = Eigen::Map<const V3<T>>(px + p * 3);
                    if (!directions) x -= Eigen::Map<const V3<T>>(pj + j * 3);
                    Eigen::Map<M34<T>> dG(gt + (n * J + j) * 12);
                    dG.template leftCols<3>() += w * gp * x.transpose();
                    if (!directions) dG.col(3) += w * gp;
                  }
                }
              });
              if (!gx && !gj && !gw) return;
              for (int64_t n = 0; n < N; ++n)
                for (int64_t p = 0; p < P; ++p) {
                  Eigen::Map<const V3<T>> gp(g + (n * P + p) * 3);
                  for (int64_t k = 0; k < W; ++k) {
                    const T w = pw[p * W + k];
                    const int64_t j = idx[p * W + k];
                    Eigen::Map<const M34<T>> G(pt + (n * J + j) * 12);
                    const V3<T> back = G.template leftCols<3>().transpose() * gp;
                    if (gx) Eigen::Map<V3<T>>(gx + p * 3) += w * back;
                    if (gj && !directions) Eigen::Map<V3<T>>(gj + j * 3) -= w * back;
                    if (gw) {
                      V3<T> x = Eigen::Map<const V3<T>>(px + p * 3);
                      if (!directions) x -= Eigen::Map<const V3<T>>(pj + j * 3);
                      V3<T> y = G.template leftCols<3>() * x;
                      if (!directions) y += G.col(3);
                      gw[p * W + k] += gp.dot(y);
                    }
                  }
                }
            });
  return out;
}

template <typename T>
Tensor<T> solve3(const Tensor<T>& A, const Tensor<T>& b) {
  const int64_t N = leading(A.shape(), {3, 3}, "solve3", "A");
  AG_CHECK(leading(b.shape(), {3}, "solve3", "b") == N && b.rank() == A.rank() - 1, "solve3: b of shape ", b.shape(),
           " does not match A ", A.shape());
  Tensor<T> out = Tensor<T>::empty(b.shape());
  const T *pa = A.data(), *pb = b.data();
  T* px = out.data();
  for (int64_t n = 0; n < N; ++n) {
    Eigen::Map<const M3<T>> a(pa + n * 9);
    const T det = a.determinant();
    AG_CHECK(invertible(a, det), "solve3: matrix ", n, " is singular (determinant ", det, ")");
    Eigen::Map<V3<T>>(px + n * 3) = a.inverse() * Eigen::Map<const V3<T>>(pb + n * 3);
  }
  // With u = A^-T g: db = u, dA = -u x^T.
  record<T>(out, OpKind::solve3, {&A, &b}, [N](Node<T>& o) {
    Node<T>&na = *o.inputs[0], &nb = *o.inputs[1];
    const T *pa = na.value.data(), *px = o.value.data(), *g = o.grad.data();
    T* ga = na.requires_grad ? na.grad_data() : nullptr;
    T* gb = nb.requires_grad ? nb.grad_data() : nullptr;
    for (int64_t n = 0; n < N; ++n) {
      const V3<T> u = Eigen::Map<const M3<T>>(pa + n * 9).transpose().inverse() * Eigen::Map<const V3<T>>(g + n * 3);
      if (gb) Eigen::Map<V3<T>>(gb + n * 3) += u;
      if (ga) Eigen::Map<M3<T>>(ga + n * 9) -= u * Eigen::Map<const V3<T>>(px + n * 3).transpose();
    }
  });
  return out;
}

template <typename T>
Tensor<T> relative_in_frame(const Tensor<T>& frames, const Tensor<T>& points, const Index& index_i,
                            const Index& index_j) {
  AG_CHECK(frames.rank() == 3 && frames.dim(1) == 3 && frames.dim(2) == 3, "relative_in_frame: frames of shape ",
           frames.shape(), ", expected [M, 3, 3]");
  const int64_t M = frames.dim(0);
  AG_CHECK(points.shape() == Shape({M, 3}), "relative_in_frame: points of shape ", points.shape(), ", expected [", M,
           ", 3] (one per frame)");
  AG_CHECK(index_i.shape.rank() == 1 && index_j.shape == index_i.shape, "relative_in_frame: indices of shapes ",
           index_i.shape, " and ", index_j.shape, ", expected two of one length");
  const int64_t Q = index_i.shape[0];
  const int64_t *I = index_i.values.data(), *J = index_j.values.data();
  for (int64_t q = 0; q < Q; ++q)
    AG_CHECK(I[q] >= 0 && I[q] < M && J[q] >= 0 && J[q] < M, "relative_in_frame: pair ", q, " (", I[q], ", ", J[q],
             ") is out of range for ", M, " rows");
  Tensor<T> out = Tensor<T>::empty(Shape({Q, 3}));
  const T *pf = frames.data(), *pp = points.data();
  T* po = out.data();
  const int64_t ranges = Q * 9 >= kParallelThreshold ? kPairRanges : 1;
  std::vector<int64_t> singular(ranges, -1);  // per range, its first pair with a singular frame
  // Each pair inverts its frame again, as solve3 does: inverting an observer's frame once for its
  // run of pairs was 3 % faster a training step, but the multiply-adds then fuse differently and
  // the results change in their last bits (so does computing the check's determinant beside the
  // product: the frame is checked once per run, apart).
  detail::parallel_for(ranges, ranges > 1, [&](int64_t r) {
    int64_t checked = -1;
    for (int64_t q = r * Q / ranges; q < (r + 1) * Q / ranges; ++q) {
      const int64_t i = I[q];
      if (i != checked) {
        Eigen::Map<const M3<T>> a(pf + i * 9);
        if (!invertible(a, a.determinant())) return void(singular[r] = q);
        checked = i;
      }
      const V3<T> d = Eigen::Map<const V3<T>>(pp + J[q] * 3) - Eigen::Map<const V3<T>>(pp + i * 3);
      Eigen::Map<V3<T>>(po + q * 3) = Eigen::Map<const M3<T>>(pf + i * 9).inverse() * d;
    }
  });
  for (const int64_t q : singular)
    if (q >= 0)
      fail("relative_in_frame: frame ", I[q], " (pair ", q, ") is singular (determinant ",
           Eigen::Map<const M3<T>>(pf + I[q] * 9).determinant(), ")");
  // As solve3's backward with u = A^-T g (dA = -u x^T, db = u), then index_select's and sub's,
  // rounded as they round (0 + ... where they add into a zeroed gradient): the frames' gradients
  // in pair order, then the points' as the i rows' (-u) and after them the j rows' (+u).
  record<T>(out, OpKind::relative_in_frame, {&frames, &points},
            [Q, ranges, I = index_i.values, J = index_j.values](Node<T>& o) {
              Node<T>&nf = *o.inputs[0], &np = *o.inputs[1];
              const T *pf = nf.value.data(), *px = o.value.data(), *g = o.grad.data();
              Storage<T> u(Q * 3);  // from the tensor pool: no fresh pages each step
              detail::parallel_for(ranges, ranges > 1, [&](int64_t r) {
                for (int64_t q = r * Q / ranges; q < (r + 1) * Q / ranges; ++q)
                  Eigen::Map<V3<T>>(u.data() + q * 3) =
                      Eigen::Map<const M3<T>>(pf + I[q] * 9).transpose().inverse() * Eigen::Map<const V3<T>>(g + q * 3);
              });
              if (nf.requires_grad) {
                T* gf = nf.grad_data();
                for (int64_t q = 0; q < Q; ++q) {
                  const T *uq = u.data() + q * 3, *xq = px + q * 3;
                  T* into = gf + I[q] * 9;
                  for (int r = 0; r < 3; ++r)
                    for (int c = 0; c < 3; ++c) into[r * 3 + c] += T(0) - uq[r] * xq[c];
                }
              }
              if (np.requires_grad) {
                T* gp = np.grad_data();
                for (int64_t q = 0; q < Q; ++q)
                  for (int c = 0; c < 3; ++c) gp[I[q] * 3 + c] += T(0) + -u.data()[q * 3 + c];
                for (int64_t q = 0; q < Q; ++q)
                  for (int c = 0; c < 3; ++c) gp[J[q] * 3 + c] += T(0) + u.data()[q * 3 + c];
              }
            });
  return out;
}

template <typename T>
Tensor<T> axis_angle_to_matrix(const Tensor<T>& w) {
  const int64_t N = leading(w.shape(), {3}, "axis_angle_to_matrix", "w");
  std::vector<int64_t> dims = w.shape().dims();
  dims.push_back(3);
  Tensor<T> out = Tensor<T>::empty(Shape(dims));
  const T* pw = w.data();
  T* py = out.data();
  detail::parallel_for(N, N * 9 >= kParallelThreshold, [&](int64_t n) {
    const V3<T> v = Eigen::Map<const V3<T>>(pw + n * 3);
    const RodriguesFactors f = rodrigues_factors(v.template cast<double>().squaredNorm());
    const M3<T> W = skew(v);
    Eigen::Map<M3<T>>(py + n * 9) = M3<T>::Identity() + T(f.a) * W + T(f.b) * (W * W);
  });
  // With E_k = [e_k]x and a', b' taken with respect to theta (d theta / d w_k = w_k / theta):
  //   dR/dw_k = (a'/theta) w_k W + a E_k + (b'/theta) w_k W^2 + b (E_k W + W E_k),
  //   dw_k += sum_ij g_ij (dR/dw_k)_ij.
  record<T>(out, OpKind::axis_angle_to_matrix, {&w}, [N](Node<T>& o) {
    Node<T>& nw = *o.inputs[0];
    const T *pw = nw.value.data(), *g = o.grad.data();
    T* gw = nw.grad_data();
    detail::parallel_for(N, N * 9 >= kParallelThreshold, [&](int64_t n) {
      const V3<T> v = Eigen::Map<const V3<T>>(pw + n * 3);
      const RodriguesFactors f = rodrigues_factors(v.template cast<double>().squaredNorm());
      const M3<T> W = skew(v), W2 = W * W;
      Eigen::Map<const M3<T>> G(g + n * 9);
      for (int k = 0; k < 3; ++k) {
        const M3<T> E = skew<T>(V3<T>::Unit(k));
        const M3<T> dR =
            T(f.da_over_theta) * v[k] * W + T(f.a) * E + T(f.db_over_theta) * v[k] * W2 + T(f.b) * (E * W + W * E);
        gw[n * 3 + k] += G.cwiseProduct(dR).sum();
      }
    });
  });
  return out;
}

#define AG_INSTANTIATE(T)                                                                                              \
  template Tensor<T> forward_kinematics(const Tensor<T>&, const Tensor<T>&, const Tensor<T>&,                          \
                                        const std::vector<int>&);                                                      \
  template Tensor<T> skin(const Tensor<T>&, const Tensor<T>&, const Tensor<T>&, const Index&, const Tensor<T>&, bool); \
  template Tensor<T> solve3(const Tensor<T>&, const Tensor<T>&);                                                       \
  template Tensor<T> relative_in_frame(const Tensor<T>&, const Tensor<T>&, const Index&, const Index&);            \
  template Tensor<T> axis_angle_to_matrix(const Tensor<T>&);
AG_INSTANTIATE(float)
AG_INSTANTIATE(double)

}  // namespace ag
