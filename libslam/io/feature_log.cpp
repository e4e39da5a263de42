#include "io/feature_log.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace sp {
namespace {

constexpr double kSubpixels = 100.0;  // keypoint coordinates are written to 1/100 px

double rounded(float value) { return std::round(static_cast<double>(value) * kSubpixels) / kSubpixels; }

}  // namespace

FeatureLog::FeatureLog(const std::filesystem::path& file) : file_(file), out_(file) {
  if (!out_) throw Error(file.string() + ": cannot create the features file");
  const nlohmann::json header = {{"format", "stillpoint-features"}, {"version", kFeatureLogVersion}};
  out_ << header.dump() << '\n';
}

void FeatureLog::write(const FrameFeatures& frame) {
  nlohmann::json x = nlohmann::json::array(), y = nlohmann::json::array(), level = nlohmann::json::array();
  for (const cv::KeyPoint& k : frame.keypoints) {
    x.push_back(rounded(k.pt.x));
    y.push_back(rounded(k.pt.y));
    level.push_back(k.octave);
  }
  const nlohmann::json line = {{"frame", frame.index}, {"t", frame.stamp.seconds()}, {"map", frame.map},
                               {"x", x},           {"y", y},                      {"level", level},
                               {"point", frame.points}};
  out_ << line.dump() << '\n';
  if (!out_) throw Error(file_.string() + ": cannot write the features of frame " + std::to_string(frame.index));
}

}  // namespace sp
