#include "geometry/resample.h"

#include "geometry/rotation.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace geo {

void resample_clip(const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root, int J, double fi, double fo,
                   Eigen::MatrixX4d& Qo, Eigen::MatrixX3d& ro) {
  const Eigen::Index T = root.rows();
  if (J <= 0 || Q.rows() != T * J)
    throw std::invalid_argument("resample_clip: Q has " + std::to_string(Q.rows()) + " rows for " + std::to_string(T) +
                                " frames of " + std::to_string(J) + " joints");
  if (!(fi > 0) || !(fo > 0)) throw std::invalid_argument("resample_clip: frame times must be positive");
  if (T == 0) {
    Qo.resize(0, 4);
    ro.resize(0, 3);
    return;
  }
  const double ratio = fo / fi;  // input frames per output frame
  const Eigen::Index K = static_cast<Eigen::Index>(std::floor((T - 1) / ratio + 1e-9)) + 1;
  Qo.resize(K * J, 4);
  ro.resize(K, 3);
  for (Eigen::Index k = 0; k < K; ++k) {
    double x = k * ratio;
    if (std::abs(x - std::round(x)) < 1e-9) x = std::round(x);
    Eigen::Index a = static_cast<Eigen::Index>(std::floor(x));
    if (a >= T - 1) a = T - 1;
    const double s = a >= T - 1 ? 0.0 : x - static_cast<double>(a);
    const Eigen::Index b = std::min(a + 1, T - 1);
    ro.row(k) = (1 - s) * root.row(a) + s * root.row(b);
    for (int j = 0; j < J; ++j) {
      if (s == 0.0) {
        Qo.row(k * J + j) = Q.row(a * J + j);
      } else {
        const Eigen::Quaterniond q = slerp(quat_from_row(Q.row(a * J + j).transpose()), quat_from_row(Q.row(b * J + j).transpose()), s);
        Qo.row(k * J + j) = quat_to_row(q).transpose();
      }
    }
  }
}

}  // namespace geo
