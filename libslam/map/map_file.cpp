#include "map/map_file.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/strings.h"
#include "io/trajectory.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "map files are little-endian");

namespace sp {
namespace {

constexpr std::size_t kHeaderBytes = 16;  // magic + version + reserved
constexpr std::size_t kChecksumBytes = 8;
constexpr double kCameraTolerance = 1e-6;

// FNV-1a over the bytes: detects damage in transfer or on disk (not an authentication).
std::uint64_t digest(const char* data, std::size_t size) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

class Writer {
 public:
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void put_size(std::size_t n) { put<std::uint64_t>(n); }
  template <class T>
  void put_vector(const std::vector<T>& values) {
    put_size(values.size());
    for (const T& v : values) put(v);
  }
  void put_mat(const cv::Mat& m) {  // CV_8UC1 descriptor matrices
    put<std::int32_t>(m.rows);
    put<std::int32_t>(m.cols);
    for (int r = 0; r < m.rows; ++r) out_.append(m.ptr<char>(r), static_cast<std::size_t>(m.cols));
  }
  void put_se3(const SE3& T) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) put<double>(T.matrix()(r, c));
    }
  }
  std::string& text() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::filesystem::path& path, const std::string& data, std::size_t begin, std::size_t end)
      : path_(path), data_(data), at_(begin), end_(end) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T value;
    std::memcpy(&value, data_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::size_t get_size(std::size_t element_bytes) {
    const auto n = get<std::uint64_t>();
    if (element_bytes > 0 && n > (end_ - at_) / element_bytes) truncated();
    return static_cast<std::size_t>(n);
  }
  template <class T>
  std::vector<T> get_vector() {
    std::vector<T> out(get_size(sizeof(T)));
    for (T& v : out) v = get<T>();
    return out;
  }
  cv::Mat get_mat() {
    const int rows = get<std::int32_t>(), cols = get<std::int32_t>();
    if (rows < 0 || cols < 0) fail("a negative matrix size");
    need(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols));
    cv::Mat m(rows, cols, CV_8UC1);
    for (int r = 0; r < rows; ++r) {
      std::memcpy(m.ptr<char>(r), data_.data() + at_, static_cast<std::size_t>(cols));
      at_ += static_cast<std::size_t>(cols);
    }
    return m;
  }
  SE3 get_se3() {
    SE3 T = SE3::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) T.matrix()(r, c) = get<double>();
    }
    return T;
  }
  bool done() const { return at_ == end_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path_.string() + ": damaged map file (" + what + " at byte " + std::to_string(at_) + ")");
  }

 private:
  void need(std::size_t bytes) {
    if (bytes > end_ - at_) truncated();
  }
  [[noreturn]] void truncated() const { fail("it ends early: truncated"); }

  const std::filesystem::path& path_;
  const std::string& data_;
  std::size_t at_, end_;
};

void put_context(Writer& w, const MapContext& c) {
  w.put(c.vocabulary);
  for (double v : {c.fx, c.fy, c.cx, c.cy, c.baseline}) w.put(v);
  w.put<std::int32_t>(c.width);
  w.put<std::int32_t>(c.height);
}

MapContext get_context(Reader& r) {
  MapContext c;
  c.vocabulary = r.get<std::uint64_t>();
  c.fx = r.get<double>();
  c.fy = r.get<double>();
  c.cx = r.get<double>();
  c.cy = r.get<double>();
  c.baseline = r.get<double>();
  c.width = r.get<std::int32_t>();
  c.height = r.get<std::int32_t>();
  return c;
}

void put_keyframe(Writer& w, const KeyFrame& k) {
  w.put<std::int64_t>(k.id);
  w.put_size(k.frame_index);
  w.put<std::int64_t>(k.stamp.ns);
  w.put_se3(k.T_cw);
  w.put_size(k.features.keypoints.size());
  for (const cv::KeyPoint& p : k.features.keypoints) {
    for (float v : {p.pt.x, p.pt.y, p.size, p.angle, p.response}) w.put(v);
    w.put<std::int32_t>(p.octave);
  }
  for (const Eigen::Vector2d& u : k.features.undistorted) {
    w.put(u.x());
    w.put(u.y());
  }
  w.put_mat(k.features.descriptors);
  w.put_size(k.features.masked_out);
  w.put_vector(k.depth.depth);
  w.put_vector(k.depth.right_u);
  w.put_vector(k.points);
  w.put_size(k.covisible.size());
  for (const auto& [other, weight] : k.covisible) {
    w.put<std::int64_t>(other);
    w.put<std::int32_t>(weight);
  }
  w.put<std::int64_t>(k.parent);
  w.put_vector(k.dynamic);
  w.put_size(k.bow.words.size());
  for (const auto& [word, weight] : k.bow.words) {
    w.put(word);
    w.put(weight);
  }
  w.put_size(k.words.nodes.size());
  for (const auto& [node, features] : k.words.nodes) {
    w.put(node);
    w.put_vector(features);
  }
  w.put_vector(std::vector<Id>(k.loop_edges.begin(), k.loop_edges.end()));
}

KeyFrame get_keyframe(Reader& r, std::uint32_t version) {
  KeyFrame k;
  k.id = r.get<std::int64_t>();
  k.frame_index = static_cast<std::size_t>(r.get<std::uint64_t>());
  k.stamp.ns = r.get<std::int64_t>();
  k.T_cw = r.get_se3();
  const std::size_t n = r.get_size(24);
  k.features.keypoints.resize(n);
  for (cv::KeyPoint& p : k.features.keypoints) {
    p.pt.x = r.get<float>();
    p.pt.y = r.get<float>();
    p.size = r.get<float>();
    p.angle = r.get<float>();
    p.response = r.get<float>();
    p.octave = r.get<std::int32_t>();
  }
  k.features.undistorted.resize(n);
  for (Eigen::Vector2d& u : k.features.undistorted) {
    u.x() = r.get<double>();
    u.y() = r.get<double>();
  }
  k.features.descriptors = r.get_mat();
  k.features.masked_out = static_cast<std::size_t>(r.get<std::uint64_t>());
  k.depth.depth = r.get_vector<float>();
  k.depth.right_u = r.get_vector<float>();
  k.points = r.get_vector<Id>();
  const bool consistent = static_cast<std::size_t>(k.features.descriptors.rows) == n && k.depth.depth.size() == n &&
                          k.depth.right_u.size() == n && k.points.size() == n;
  if (!consistent) r.fail("keyframe " + std::to_string(k.id) + " with inconsistent feature counts");
  for (std::size_t c = r.get_size(12); c > 0; --c) {
    const Id other = r.get<std::int64_t>();
    k.covisible[other] = r.get<std::int32_t>();
  }
  k.parent = r.get<std::int64_t>();
  k.dynamic = r.get_vector<unsigned char>();
  k.bow.words.resize(r.get_size(12));
  for (auto& [word, weight] : k.bow.words) {
    word = r.get<WordId>();
    weight = r.get<double>();
  }
  k.words.nodes.resize(r.get_size(12));
  for (auto& [node, features] : k.words.nodes) {
    node = r.get<NodeId>();
    features = r.get_vector<std::uint32_t>();
  }
  if (version >= kLoopEdgesSinceVersion) {
    for (Id other : r.get_vector<Id>()) k.loop_edges.insert(other);
  }
  return k;
}

void put_point(Writer& w, const MapPoint& p) {
  w.put<std::int64_t>(p.id);
  for (int i = 0; i < 3; ++i) w.put(p.position[i]);
  w.put_mat(p.descriptor);
  for (int i = 0; i < 3; ++i) w.put(p.normal[i]);
  w.put(p.min_distance);
  w.put(p.max_distance);
  w.put<std::int32_t>(p.reference_level);
  w.put(p.reference_distance);
  w.put_size(p.observations.size());
  for (const auto& [keyframe, keypoint] : p.observations) {
    w.put<std::int64_t>(keyframe);
    w.put<std::int32_t>(keypoint);
  }
  w.put<std::int64_t>(p.first_keyframe);
  w.put<std::int32_t>(p.visible);
  w.put<std::int32_t>(p.found);
}

MapPoint get_point(Reader& r) {
  MapPoint p;
  p.id = r.get<std::int64_t>();
  for (int i = 0; i < 3; ++i) p.position[i] = r.get<double>();
  p.descriptor = r.get_mat();
  for (int i = 0; i < 3; ++i) p.normal[i] = r.get<double>();
  p.min_distance = r.get<double>();
  p.max_distance = r.get<double>();
  p.reference_level = r.get<std::int32_t>();
  p.reference_distance = r.get<double>();
  for (std::size_t n = r.get_size(12); n > 0; --n) {
    const Id keyframe = r.get<std::int64_t>();
    p.observations[keyframe] = r.get<std::int32_t>();
  }
  p.first_keyframe = r.get<std::int64_t>();
  p.visible = r.get<std::int32_t>();
  p.found = r.get<std::int32_t>();
  return p;
}

void check_context(const std::filesystem::path& path, const MapContext& found, const MapContext& expected) {
  const auto hex = [](std::uint64_t v) { return v == 0 ? std::string("none") : hex64(v); };
  if (found.vocabulary != expected.vocabulary) {
    throw Error(path.string() + ": made with vocabulary " + hex(found.vocabulary) + ", this run's is " +
                hex(expected.vocabulary) +
                " (place.vocabulary): its keyframes' words would not match; use the "
                "vocabulary it was made with");
  }
  const bool same_camera =
      std::abs(found.fx - expected.fx) < kCameraTolerance && std::abs(found.fy - expected.fy) < kCameraTolerance &&
      std::abs(found.cx - expected.cx) < kCameraTolerance && std::abs(found.cy - expected.cy) < kCameraTolerance &&
      found.width == expected.width && found.height == expected.height &&
      std::abs(found.baseline - expected.baseline) < kCameraTolerance;
  if (!same_camera) {
    throw Error(path.string() + ": made with another camera (fx " + std::to_string(found.fx) + ", " +
                std::to_string(found.width) + "x" + std::to_string(found.height) + ", baseline " +
                std::to_string(found.baseline) + ") than this run's (fx " + std::to_string(expected.fx) + ", " +
                std::to_string(expected.width) + "x" + std::to_string(expected.height) + ", baseline " +
                std::to_string(expected.baseline) + ")");
  }
}

}  // namespace

void save_atlas(const Atlas& atlas, const MapContext& context, const std::filesystem::path& path) {
  Writer w;
  w.text().append(kMapMagic, sizeof kMapMagic);
  w.put(kMapFormatVersion);
  w.put<std::uint32_t>(0);  // reserved
  put_context(w, context);
  // Maps merged into another are empty shells that keep the run's map indices: not saved.
  std::vector<const Map*> maps;
  std::size_t active = 0;
  for (std::size_t m = 0; m < atlas.maps().size(); ++m) {
    if (atlas.merged_into(m)) continue;
    if (m == atlas.active_index()) active = maps.size();
    maps.push_back(&atlas.maps()[m]);
  }
  w.put_size(maps.size());
  w.put_size(active);
  for (const Map* saved : maps) {
    const Map& map = *saved;
    w.put<std::int64_t>(map.next_ids().first);
    w.put<std::int64_t>(map.next_ids().second);
    w.put_size(map.keyframes().size());
    for (const auto& [id, keyframe] : map.keyframes()) put_keyframe(w, keyframe);
    w.put_size(map.points().size());
    for (const auto& [id, point] : map.points()) put_point(w, point);
  }
  w.put(digest(w.text().data(), w.text().size()));
  write_file_atomically(path, w.text());
}

void load_atlas(const std::filesystem::path& path, const MapContext& expected, Atlas& atlas) {
  const std::string data = read_file_bytes(path, "map file");
  if (data.size() < sizeof kMapMagic || std::memcmp(data.data(), kMapMagic, sizeof kMapMagic) != 0) {
    throw Error(path.string() + ": not a Stillpoint map file (it does not start with SPMAP)");
  }
  if (data.size() < kHeaderBytes + kChecksumBytes) throw Error(path.string() + ": truncated map file");
  std::uint32_t version;
  std::memcpy(&version, data.data() + sizeof kMapMagic, sizeof version);
  if (version > kMapFormatVersion) {
    throw Error(path.string() + ": written in map format version " + std::to_string(version) +
                ", newer than this build reads (" + std::to_string(kMapFormatVersion) + "); update Stillpoint");
  }
  if (version == 0) throw Error(path.string() + ": map format version 0 is not a valid version");
  std::uint64_t stored;
  std::memcpy(&stored, data.data() + data.size() - kChecksumBytes, sizeof stored);
  if (stored != digest(data.data(), data.size() - kChecksumBytes)) {
    throw Error(path.string() + ": corrupt or truncated map file: its checksum does not match its content");
  }
  Reader r(path, data, kHeaderBytes, data.size() - kChecksumBytes);
  check_context(path, get_context(r), expected);
  const std::size_t count = r.get_size(16);
  const std::size_t active = static_cast<std::size_t>(r.get<std::uint64_t>());
  if (count == 0 || active >= count) r.fail("no maps, or an active map outside them");
  std::deque<Map> maps(count);
  for (Map& map : maps) {
    const Id next_keyframe = r.get<std::int64_t>(), next_point = r.get<std::int64_t>();
    if (next_keyframe < 0 || next_point < 0) r.fail("negative next keyframe or point id");
    for (std::size_t n = r.get_size(1); n > 0; --n) {
      KeyFrame k = get_keyframe(r, version);
      if (k.id < 0 || k.id >= next_keyframe)
        r.fail("keyframe id " + std::to_string(k.id) + " outside 0.." + std::to_string(next_keyframe - 1));
      map.restore_keyframe(std::move(k));
    }
    for (std::size_t n = r.get_size(1); n > 0; --n) {
      MapPoint p = get_point(r);
      if (p.id < 0 || p.id >= next_point)
        r.fail("point id " + std::to_string(p.id) + " outside 0.." + std::to_string(next_point - 1));
      map.restore_point(std::move(p));
    }
    map.set_next_ids(next_keyframe, next_point);
  }
  if (!r.done()) r.fail("unexpected data after the last map");
  atlas.replace_maps(std::move(maps), active);
}

}  // namespace sp
