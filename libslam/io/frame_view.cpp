#include "io/frame_view.h"

#include <cmath>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace sp {
namespace {

using nlohmann::json;

constexpr double kSubpixels = 100.0;     // keypoint coordinates are written to 1/100 px
constexpr double kMillimetres = 1000.0;  // point positions are written to 1 mm

double rounded(double value, double steps) { return std::round(value * steps) / steps; }

json keypoint_fields(const FrameView& frame) {
  json x = json::array(), y = json::array(), level = json::array();
  for (const cv::KeyPoint& k : frame.keypoints) {
    x.push_back(rounded(k.pt.x, kSubpixels));
    y.push_back(rounded(k.pt.y, kSubpixels));
    level.push_back(k.octave);
  }
  return {{"frame", frame.index}, {"t", frame.stamp.seconds()}, {"map", frame.map}, {"x", x}, {"y", y},
          {"level", level},       {"point", frame.points}};
}

// Non-zero pixels as [row, first column, length] runs, flattened.
json mask_runs(const cv::Mat& mask) {
  json runs = json::array();
  for (int row = 0; row < mask.rows; ++row) {
    const unsigned char* pixels = mask.ptr<unsigned char>(row);
    for (int col = 0; col < mask.cols;) {
      if (pixels[col] == 0) {
        ++col;
        continue;
      }
      const int start = col;
      while (col < mask.cols && pixels[col] != 0) ++col;
      runs.push_back(row);
      runs.push_back(start);
      runs.push_back(col - start);
    }
  }
  return runs;
}

json pose_json(const SE3& T_wc) {
  const Eigen::Quaterniond q(T_wc.rotation());
  const Eigen::Vector3d t = T_wc.translation();
  return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
}

}  // namespace

std::string feature_line(const FrameView& frame) { return keypoint_fields(frame).dump(); }

std::string stream_record(const FrameView& frame, const StreamCamera& camera) {
  json record = {{"format", "stillpoint-stream"}, {"version", kStreamVersion}, {"type", "frame"}};
  record.update(keypoint_fields(frame));
  record["camera"] = {camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy};
  record["state"] = frame.state;
  record["pose"] = frame.T_wc ? pose_json(*frame.T_wc) : json(nullptr);
  json positions = json::array();
  for (const Eigen::Vector3d& p : frame.positions) {
    positions.push_back(rounded(p.x(), kMillimetres));
    positions.push_back(rounded(p.y(), kMillimetres));
    positions.push_back(rounded(p.z(), kMillimetres));
  }
  record["positions"] = positions;
  record["mask_size"] = {frame.mask.cols, frame.mask.rows};
  record["mask_runs"] = frame.mask.empty() ? json::array() : mask_runs(frame.mask);
  record["keyframe"] = frame.keyframe;
  return record.dump();
}

std::string stream_end_record(std::size_t frames, std::size_t dropped) {
  return json{{"format", "stillpoint-stream"},
              {"version", kStreamVersion},
              {"type", "end"},
              {"frames", frames},
              {"dropped", dropped}}
      .dump();
}

}  // namespace sp
