#include "loop/similarity.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <random>

#include "core/error.h"

namespace sp {

namespace {

constexpr std::size_t kMinimalSet = 3;

bool reprojects(const Eigen::Vector3d& p, const Eigen::Vector2d& uv, double sigma, const ProjectionModel& model,
                double chi2) {
  if (p.z() <= 0.0) return false;
  const Eigen::Vector2d predicted(model.fx * p.x() / p.z() + model.cx, model.fy * p.y() / p.z() + model.cy);
  return (predicted - uv).squaredNorm() <= chi2 * sigma * sigma;
}

std::size_t count_inliers(const std::vector<PointPair>& pairs, const Similarity& S_ab, const ProjectionModel& model,
                          double chi2, std::vector<bool>& inlier) {
  const Similarity S_ba = S_ab.inverse();
  inlier.assign(pairs.size(), false);
  std::size_t count = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    inlier[i] = agrees(pairs[i], S_ab, S_ba, model, chi2);
    count += inlier[i] ? 1 : 0;
  }
  return count;
}

std::vector<PointPair> selected(const std::vector<PointPair>& pairs, const std::vector<bool>& keep) {
  std::vector<PointPair> out;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (keep[i]) out.push_back(pairs[i]);
  }
  return out;
}

}  // namespace

Similarity Similarity::operator*(const Similarity& other) const {
  Similarity out;
  out.scale = scale * other.scale;
  out.R = R * other.R;
  out.t = scale * (R * other.t) + t;
  return out;
}

Similarity Similarity::inverse() const {
  Similarity out;
  out.scale = 1.0 / scale;
  out.R = R.transpose();
  out.t = -(out.scale * (out.R * t));
  return out;
}

SE3 Similarity::rigid() const {
  SE3 T = SE3::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

Similarity Similarity::from(const SE3& T) {
  Similarity out;
  out.R = T.rotation();
  out.t = T.translation();
  return out;
}

Similarity align(const std::vector<PointPair>& pairs, bool fix_scale) {
  if (pairs.size() < kMinimalSet) throw Error("align: a similarity needs at least 3 point pairs");
  Eigen::Matrix3Xd from(3, static_cast<Eigen::Index>(pairs.size()));
  Eigen::Matrix3Xd to(3, static_cast<Eigen::Index>(pairs.size()));
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    from.col(static_cast<Eigen::Index>(i)) = pairs[i].b;
    to.col(static_cast<Eigen::Index>(i)) = pairs[i].a;
  }
  const Eigen::Matrix4d M = Eigen::umeyama(from, to, !fix_scale);
  Similarity S;
  const Eigen::Matrix3d sR = M.topLeftCorner<3, 3>();
  S.scale = fix_scale ? 1.0 : std::cbrt(sR.determinant());
  S.R = sR / S.scale;
  S.t = M.topRightCorner<3, 1>();
  return S;
}

bool agrees(const PointPair& p, const Similarity& S_ab, const Similarity& S_ba, const ProjectionModel& model,
            double chi2) {
  return reprojects(S_ab * p.b, p.uv_a, p.sigma_a, model, chi2) &&
         reprojects(S_ba * p.a, p.uv_b, p.sigma_b, model, chi2);
}

SimilarityEstimate estimate_similarity(const std::vector<PointPair>& pairs, const ProjectionModel& model,
                                       const SimilarityRansacOptions& options) {
  SimilarityEstimate best;
  if (pairs.size() < std::max(kMinimalSet, options.min_inliers)) return best;
  std::mt19937 random(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, pairs.size() - 1);
  std::vector<bool> inlier;
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    std::size_t i = pick(random), j = pick(random), k = pick(random);
    if (i == j || j == k || i == k) continue;
    const Eigen::Vector3d ab = pairs[j].b - pairs[i].b, ac = pairs[k].b - pairs[i].b;
    if (ab.cross(ac).squaredNorm() < 1e-12) continue;  // collinear: no unique rotation
    const Similarity S = align({pairs[i], pairs[j], pairs[k]}, options.fix_scale);
    const std::size_t count = count_inliers(pairs, S, model, options.chi2, inlier);
    if (count > best.inliers) {
      best.inliers = count;
      best.S_ab = S;
      best.inlier = inlier;
    }
  }
  if (best.inliers < std::max(kMinimalSet, options.min_inliers)) return SimilarityEstimate{};
  // Refit on every inlier of the best hypothesis, then classify again.
  const Similarity refined = align(selected(pairs, best.inlier), options.fix_scale);
  const std::size_t count = count_inliers(pairs, refined, model, options.chi2, inlier);
  if (count >= best.inliers) {
    best.S_ab = refined;
    best.inlier = inlier;
    best.inliers = count;
  }
  best.found = best.inliers >= options.min_inliers;
  return best;
}

}  // namespace sp
