#include "tracking/relocaliser.h"

#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>

#include "place/bow_matcher.h"

namespace sp {

namespace {

constexpr double kPnpConfidence = 0.99;

// cv::solvePnPRansac's rvec/tvec (camera from world) as an SE3.
SE3 pose_from_pnp(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat rotation;
  cv::Rodrigues(rvec, rotation);
  Eigen::Matrix3d R;
  cv::cv2eigen(rotation, R);
  SE3 T = SE3::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return T;
}

}  // namespace

Relocaliser::Relocaliser(const PlaceOptions& options, const PoseSearch& search, int local_keyframes)
    : options_(options), search_(search), local_keyframes_(local_keyframes) {}

std::vector<Id> Relocaliser::candidate_local_map(const Map& map, const KeyFrame& candidate) const {
  const std::vector<Id> covisible = map.best_covisible(candidate.id, static_cast<std::size_t>(local_keyframes_));
  std::set<Id> keyframes(covisible.begin(), covisible.end());
  keyframes.insert(candidate.id);
  return map.points_seen_by(keyframes);
}

bool Relocaliser::verify(const TrackingFrame& frame, const Map& map, const KeyFrame& candidate,
                         Relocalisation& out) const {
  std::vector<bool> usable(candidate.points.size(), false);
  for (std::size_t i = 0; i < candidate.points.size(); ++i) {
    usable[i] = candidate.points[i] != kNoId && map.point(candidate.points[i]) != nullptr;
  }
  const std::vector<Match> matches =
      match_by_words(candidate.features.descriptors, candidate.words, candidate.features.keypoints, usable,
                     frame.features.descriptors, frame.words, frame.features.keypoints);
  if (matches.size() < static_cast<std::size_t>(options_.min_word_matches)) return false;
  std::vector<cv::Point3d> world;
  std::vector<cv::Point2d> image;
  for (const Match& m : matches) {
    const Eigen::Vector3d& X = map.point(candidate.points[static_cast<std::size_t>(m.query)])->position;
    const Eigen::Vector2d& uv = frame.features.undistorted[static_cast<std::size_t>(m.train)];
    world.emplace_back(X.x(), X.y(), X.z());
    image.emplace_back(uv.x(), uv.y());
  }
  const PinholeCamera& camera = search_.camera();
  const PinholeOptions& k = camera.intrinsics();
  const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const bool solved =
      cv::solvePnPRansac(world, image, K, cv::noArray(), rvec, tvec, false, options_.pnp_iterations,
                         static_cast<float>(options_.pnp_error_px), kPnpConfidence, inliers, cv::SOLVEPNP_EPNP);
  if (!solved || inliers.size() < static_cast<std::size_t>(options_.min_pnp_inliers)) return false;
  SE3 T_cw = pose_from_pnp(rvec, tvec);
  std::vector<Id> matched(frame.features.size(), kNoId);
  for (int i : inliers) {
    const Match& m = matches[static_cast<std::size_t>(i)];
    matched[static_cast<std::size_t>(m.train)] = candidate.points[static_cast<std::size_t>(m.query)];
  }
  std::size_t good = search_.optimize(frame, map, T_cw, matched);
  out.inliers = std::max(out.inliers, good);
  if (good < static_cast<std::size_t>(options_.min_pnp_inliers)) return false;
  search_.match_by_projection(frame, candidate_local_map(map, candidate), map, T_cw, options_.search_radius_px,
                              matched);
  good = search_.optimize(frame, map, T_cw, matched);
  out.inliers = std::max(out.inliers, good);
  if (good < static_cast<std::size_t>(options_.min_inliers)) return false;
  out.success = true;
  out.T_cw = T_cw;
  out.keyframe = candidate.id;
  out.matched = std::move(matched);
  out.inliers = good;
  return true;
}

Relocalisation Relocaliser::relocalise(const TrackingFrame& frame, const Map& map) const {
  Relocalisation out;
  if (!frame.has_words || frame.bow.empty()) return out;
  const std::vector<PlaceCandidate> candidates = map.place_candidates(frame.bow, options_.query());
  out.candidates = candidates.size();
  for (const PlaceCandidate& candidate : candidates) {
    if (out.tried == static_cast<std::size_t>(options_.max_candidates)) break;
    const KeyFrame* keyframe = map.keyframe(candidate.keyframe);
    if (!keyframe) continue;
    ++out.tried;
    if (verify(frame, map, *keyframe, out)) return out;
  }
  return out;
}

}  // namespace sp
