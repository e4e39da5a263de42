#include "dynamic/pose_history.h"

namespace sp {

PoseHistory::PoseHistory(const PinholeOptions& k) { K_ << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1; }

void PoseHistory::add(std::size_t frame, const SE3& T_cw) {
  poses_[frame] = T_cw;
  while (poses_.size() > kKept) poses_.erase(poses_.begin());
}

CameraPrior PoseHistory::rotation_homography(std::size_t from, std::size_t to) const {
  const auto source = poses_.find(from);
  const auto last = poses_.find(to - 1);
  if (to == 0 || source == poses_.end() || last == poses_.end()) return std::nullopt;
  SE3 predicted = last->second;
  const auto before = poses_.find(to - 2);
  if (to >= 2 && before != poses_.end()) predicted = (last->second * before->second.inverse()) * last->second;
  const Eigen::Matrix3d R = predicted.linear() * source->second.linear().transpose();
  const Eigen::Matrix3d H = K_ * R * K_.inverse();
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = H(r, c);
  }
  return out;
}

}  // namespace sp
