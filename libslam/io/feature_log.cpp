#include "io/feature_log.h"

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace sp {

FeatureLog::FeatureLog(const std::filesystem::path& file) : file_(file), out_(file) {
  if (!out_) throw Error(file.string() + ": cannot create the features file");
  const nlohmann::json header = {{"format", "stillpoint-features"}, {"version", kFeatureLogVersion}};
  out_ << header.dump() << '\n';
}

void FeatureLog::write(const FrameView& frame) {
  out_ << feature_line(frame) << '\n';
  if (!out_) throw Error(file_.string() + ": cannot write the features of frame " + std::to_string(frame.index));
}

}  // namespace sp
