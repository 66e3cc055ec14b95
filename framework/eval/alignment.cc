#include "framework/eval/alignment.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

#include "framework/core/check.h"

namespace ccgs::eval {

std::array<double, 3> Similarity::Apply(const std::array<double, 3>& x) const {
  std::array<double, 3> y{};
  for (int r = 0; r < 3; ++r) {
    y[r] = scale * (rotation[r * 3] * x[0] + rotation[r * 3 + 1] * x[1] + rotation[r * 3 + 2] * x[2]) + translation[r];
  }
  return y;
}

void Similarity::ApplyInPlace(std::span<float> xyz) const {
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const auto y = Apply({xyz[i], xyz[i + 1], xyz[i + 2]});
    for (int c = 0; c < 3; ++c) xyz[i + c] = static_cast<float>(y[c]);
  }
}

SimilarityFit FitSimilarity(std::span<const double> source, std::span<const double> target) {
  CCGS_CHECK_INPUT(source.size() == target.size() && source.size() % 3 == 0,
                   "alignment: " << source.size() / 3 << " source points but " << target.size() / 3 << " targets");
  const Eigen::Index n = static_cast<Eigen::Index>(source.size() / 3);
  CCGS_CHECK_INPUT(n >= 3, "alignment: a similarity needs at least 3 matched points, got " << n);
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      src(c, i) = source[static_cast<std::size_t>(i) * 3 + c];
      dst(c, i) = target[static_cast<std::size_t>(i) * 3 + c];
      CCGS_CHECK_INPUT(std::isfinite(src(c, i)) && std::isfinite(dst(c, i)),
                       "alignment: matched point " << i << " is not finite");
    }
  }
  // Collinear (or coincident) sources leave the rotation about their line undetermined.
  const Eigen::Matrix3Xd centred = src.colwise() - src.rowwise().mean();
  const Eigen::Vector3d spread = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
  CCGS_CHECK_INPUT(spread(0) > 0 && spread(1) > 1e-6 * spread(0),
                   "alignment: the " << n << " source points are collinear or coincide (camera centres along one "
                                     << "line?); a similarity is not determined");
  const Eigen::Matrix4d m = Eigen::umeyama(src, dst, true);
  SimilarityFit fit;
  fit.pairs = static_cast<int>(n);
  const Eigen::Matrix3d sr = m.topLeftCorner<3, 3>();
  fit.transform.scale = std::cbrt(sr.determinant());
  const Eigen::Matrix3d r = sr / fit.transform.scale;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) fit.transform.rotation[a * 3 + b] = r(a, b);
    fit.transform.translation[a] = m(a, 3);
  }
  double sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto y = fit.transform.Apply({src(0, i), src(1, i), src(2, i)});
    sum += (Eigen::Vector3d(y[0], y[1], y[2]) - dst.col(i)).squaredNorm();
  }
  fit.rms = std::sqrt(sum / static_cast<double>(n));
  return fit;
}

}  // namespace ccgs::eval
