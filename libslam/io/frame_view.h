#pragma once
// What a viewer sees of one tracked frame: its keypoints and the map points they tracked, the pose,
// the dynamic mask, and the keyframe made from it. Filled by the tracking stage only when an output
// wants it (--save-features: io/feature_log.h; --stream: io/frame_stream.h).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "core/se3.h"
#include "core/timestamp.h"

namespace sp {

struct FrameView {
  std::size_t index = 0;
  Timestamp stamp;
  std::size_t map = 0;                     // the atlas map the point ids belong to
  std::string state;                       // tracking state (OK, RECENTLY_LOST, ...)
  std::optional<SE3> T_wc;                 // the camera in the map's world, when tracked
  std::vector<cv::KeyPoint> keypoints;     // image pixels (distorted, as extracted)
  std::vector<std::int64_t> points;        // per keypoint: the map point it tracked, -1 none
  std::vector<Eigen::Vector3d> positions;  // per keypoint with a point: that point's position (world)
  cv::Mat mask;                            // the exclusion mask (CV_8UC1, non-zero = dynamic); may be empty
  std::int64_t keyframe = -1;              // the keyframe made from this frame, -1 none
};

}  // namespace sp

namespace sp {

inline constexpr int kStreamVersion = 1;

// The pinhole the keypoints are in (stereo: the rectified left camera), sent with every record.
struct StreamCamera {
  int width = 0, height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
};

// One features.jsonl line (io/feature_log.h; docs/formats.md), without the newline.
std::string feature_line(const FrameView& frame);
// One --stream record (io/frame_stream.h; docs/formats.md): the feature line's fields plus type,
// version, state, pose, tracked point positions, the mask as row runs and the keyframe.
std::string stream_record(const FrameView& frame, const StreamCamera& camera);
// The stream's last record: the run ended (`frames` processed, `dropped` records not delivered).
std::string stream_end_record(std::size_t frames, std::size_t dropped);

}  // namespace sp
