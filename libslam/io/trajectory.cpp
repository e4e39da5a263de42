#include "io/trajectory.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "io/text_table.h"

namespace sp {

namespace {
constexpr int kTumFields = 8;
constexpr double kUnitQuaternionTolerance = 1e-3;  // |q| may deviate this much from 1 (rounding)
}  // namespace

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path temporary = path.string() + ".partial";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(temporary.string() + ": cannot open for writing");
    out << text;
    out.flush();
    if (!out) throw Error(temporary.string() + ": write failed");
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw Error(path.string() + ": cannot move the finished file into place: " + error.message());
}

std::string read_file_bytes(const std::filesystem::path& path, const std::string& what) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) throw Error(path.string() + ": no such " + what);
  const auto size = std::filesystem::file_size(path, error);
  std::ifstream in(path, std::ios::binary);
  if (error || !in) throw Error(path.string() + ": cannot open the " + what);
  std::string data(size, '\0');
  if (size > 0 && !in.read(data.data(), static_cast<std::streamsize>(size)))
    throw Error(path.string() + ": read failed");
  return data;
}

void write_tum_trajectory(const std::filesystem::path& path, const std::vector<StampedPose>& poses) {
  std::ostringstream out;
  char buffer[256];
  for (const StampedPose& pose : poses) {
    const Eigen::Vector3d t = pose.T_wc.translation();
    const Eigen::Quaterniond q(pose.T_wc.linear());
    std::snprintf(buffer, sizeof(buffer), " %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t.x(), t.y(), t.z(), q.x(), q.y(),
                  q.z(), q.w());
    out << format_seconds(pose.stamp) << buffer;
  }
  write_file_atomically(path, out.str());
}

std::vector<StampedPose> read_tum_trajectory(const std::filesystem::path& path) {
  std::vector<StampedPose> poses;
  for (const TextRow& row : read_text_table(path, ' ')) {
    const std::string where = path.string() + ":" + std::to_string(row.line) + ": ";
    if (row.fields.size() != kTumFields) {
      throw DatasetError(where + "expected 8 fields 't tx ty tz qx qy qz qw', got " +
                         std::to_string(row.fields.size()));
    }
    const auto stamp = parse_seconds(row.fields[0]);
    if (!stamp) throw DatasetError(where + "'" + row.fields[0] + "' is not a timestamp in seconds");
    double v[kTumFields - 1];
    for (int i = 0; i < kTumFields - 1; ++i) {
      const std::string& text = row.fields[static_cast<std::size_t>(i + 1)];
      char* end = nullptr;
      v[i] = std::strtod(text.c_str(), &end);
      if (!end || *end != '\0' || !std::isfinite(v[i])) {
        std::string message = where;
        message += "'" + text + "' is not a finite number";
        throw DatasetError(message);
      }
    }
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1.0) > kUnitQuaternionTolerance) {
      throw DatasetError(where + "quaternion is not of unit length (|q| = " + std::to_string(q.norm()) + ")");
    }
    if (!poses.empty() && !(poses.back().stamp < *stamp)) {
      throw DatasetError(where + "timestamp " + row.fields[0] + " does not increase (duplicate or unsorted)");
    }
    poses.push_back({*stamp, se3_from_translation_quaternion({v[0], v[1], v[2]}, q)});
  }
  if (poses.empty()) throw DatasetError(path.string() + ": no poses in the file");
  return poses;
}

}  // namespace sp
