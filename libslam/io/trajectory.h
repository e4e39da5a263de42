#pragma once
// Trajectories in TUM format: "t tx ty tz qx qy qz qw" per line, t in seconds, the pose of the
// camera in the world (T_wc). Timestamps are written with 9 decimals from integer nanoseconds,
// so the dataset's stamps come back digit for digit.
#include <filesystem>
#include <vector>

#include "core/se3.h"
#include "core/timestamp.h"

namespace sp {

struct StampedPose {
  Timestamp stamp;
  SE3 T_wc = SE3::Identity();
};

// Writes atomically: a temporary file in the same folder, renamed over `path` when complete, so a
// crash never leaves a half-written trajectory that looks complete.
void write_tum_trajectory(const std::filesystem::path& path, const std::vector<StampedPose>& poses);

// Throws DatasetError naming the file and line for malformed lines, non-finite numbers, a
// quaternion far from unit length, and timestamps that do not strictly increase; and for a file
// with no poses.
std::vector<StampedPose> read_tum_trajectory(const std::filesystem::path& path);

// Writes `text` to `path` atomically (temporary file + rename).
void write_file_atomically(const std::filesystem::path& path, const std::string& text);
// The whole file as bytes; throws Error "<path>: no such <what>" or naming the failed read.
std::string read_file_bytes(const std::filesystem::path& path, const std::string& what);

}  // namespace sp
