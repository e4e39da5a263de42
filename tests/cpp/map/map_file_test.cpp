// Atlas files: exact round trips, and every kind of refused file named clearly.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "core/error.h"
#include "map/map_file.h"
#include "support/error_of.h"
#include "support/temp_dir.h"

namespace sp {
namespace {

using testing::TempDir;

using testing::error_of;

std::string bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write(const std::filesystem::path& path, const std::string& data) {
  std::ofstream(path, std::ios::binary) << data;
}

const MapContext kContext{0x1234, 525, 525, 319.5, 239.5, 640, 480, 0.08};

KeyFrame keyframe(std::size_t frame, double x) {
  KeyFrame k;
  k.frame_index = frame;
  k.stamp.ns = static_cast<std::int64_t>(frame) * 33'333'333;
  k.T_cw.translation() = Eigen::Vector3d(x, 0.1, -0.2);
  for (int i = 0; i < 3; ++i) {
    cv::KeyPoint p(10.0f * static_cast<float>(i), 20.0f, 31.0f, 45.0f * static_cast<float>(i), 0.5f, i);
    k.features.keypoints.push_back(p);
    k.features.undistorted.emplace_back(p.pt.x + 0.25, p.pt.y - 0.25);
  }
  k.features.descriptors = cv::Mat(3, 32, CV_8UC1);
  cv::randu(k.features.descriptors, 0, 256);
  k.depth.depth = {1.5f, -1.0f, 2.5f};
  k.depth.right_u = {5.0f, -1.0f, 7.0f};
  k.bow.words = {{3, 0.25}, {9, 0.75}};
  k.words.nodes = {{1, {0, 2}}, {4, {1}}};
  return k;
}

// Two maps: the first with two keyframes sharing a point, the second with one keyframe.
void fill(Atlas& atlas) {
  Map& first = atlas.active();
  const Id a = first.add_keyframe(keyframe(0, 0.0));
  const Id b = first.add_keyframe(keyframe(10, 0.5));
  MapPoint point;
  point.position = {1, 2, 3};
  point.descriptor = first.keyframe(a)->features.descriptors.row(0).clone();
  const Id p = first.add_point(point);
  first.add_observation(p, a, 0);
  first.add_observation(p, b, 2);
  first.update_point_statistics(p, {1.0, 1.2, 1.44});
  first.update_connections(b);
  first.keyframe(a)->loop_edges.insert(b);
  first.keyframe(b)->loop_edges.insert(a);
  Map& second = atlas.start_new_map();
  second.add_keyframe(keyframe(40, 2.0));
}

TEST(MapFile, SaveLoadSaveGivesTheSameBytesAndTheSameAtlas) {
  TempDir dir;
  Atlas atlas;
  fill(atlas);
  save_atlas(atlas, kContext, dir / "a.spmap");
  Atlas loaded;
  load_atlas(dir / "a.spmap", kContext, loaded);
  save_atlas(loaded, kContext, dir / "b.spmap");
  EXPECT_EQ(bytes(dir / "a.spmap"), bytes(dir / "b.spmap"));
  ASSERT_EQ(loaded.size(), 2u);
  EXPECT_EQ(loaded.active_index(), 1u);
  const Map& map = loaded.maps()[0];
  ASSERT_EQ(map.keyframes().size(), 2u);
  const KeyFrame& k = map.keyframes().at(1);
  const KeyFrame& original = atlas.maps()[0].keyframes().at(1);
  EXPECT_EQ(k.stamp, original.stamp);
  EXPECT_TRUE(k.T_cw.isApprox(original.T_cw, 0.0));
  EXPECT_EQ(k.features.keypoints[2].angle, 90.0f);
  EXPECT_EQ(k.features.keypoints[2].octave, 2);
  EXPECT_EQ(cv::norm(k.features.descriptors, original.features.descriptors, cv::NORM_HAMMING), 0.0);
  EXPECT_EQ(k.points, original.points);
  EXPECT_EQ(k.covisible, original.covisible);
  EXPECT_EQ(k.bow.words, original.bow.words);
  EXPECT_EQ(k.words.nodes, original.words.nodes);
  EXPECT_EQ(k.loop_edges, (std::set<Id>{0}));
  EXPECT_EQ(map.keyframes().at(0).loop_edges, (std::set<Id>{1}));
  EXPECT_EQ(map.points().at(0).observations, atlas.maps()[0].points().at(0).observations);
  EXPECT_EQ(map.indexed_keyframes(), 2u);  // the keyframe database is rebuilt from the words
  // New entities continue the saved ids.
  Atlas& writable = loaded;
  EXPECT_EQ(writable.map(0).add_keyframe(keyframe(20, 1.0)), 2);
}

TEST(MapFile, ForeignTruncatedNewerCorruptAndMismatchedFilesAreRefused) {
  TempDir dir;
  Atlas atlas;
  fill(atlas);
  save_atlas(atlas, kContext, dir / "map.spmap");
  const std::string good = bytes(dir / "map.spmap");
  Atlas target;
  const auto load = [&](const std::string& name) {
    return error_of([&] { load_atlas(dir / name, kContext, target); });
  };

  EXPECT_NE(load("missing.spmap").find("missing.spmap: no such map file"), std::string::npos);
  write(dir / "foreign.spmap", "SPVOCAB\0 not a map");
  EXPECT_NE(load("foreign.spmap").find("not a Stillpoint map file"), std::string::npos);
  write(dir / "cut.spmap", good.substr(0, good.size() / 2));
  EXPECT_NE(load("cut.spmap").find("corrupt or truncated"), std::string::npos);
  std::string newer = good;
  newer[8] = static_cast<char>(kMapFormatVersion + 1);
  write(dir / "newer.spmap", newer);
  const std::string expected_newer = "map format version " + std::to_string(kMapFormatVersion + 1) +
                                     ", newer than this build reads (" + std::to_string(kMapFormatVersion) + ")";
  EXPECT_NE(load("newer.spmap").find(expected_newer), std::string::npos);
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x01;
  write(dir / "flipped.spmap", flipped);
  EXPECT_NE(load("flipped.spmap").find("checksum does not match"), std::string::npos);

  MapContext other_vocabulary = kContext;
  other_vocabulary.vocabulary = 0x9999;
  const std::string vocabulary = error_of([&] { load_atlas(dir / "map.spmap", other_vocabulary, target); });
  EXPECT_NE(vocabulary.find("made with vocabulary 0000000000001234, this run's is 0000000000009999"), std::string::npos)
      << vocabulary;
  MapContext other_camera = kContext;
  other_camera.fx = 500;
  EXPECT_NE(error_of([&] { load_atlas(dir / "map.spmap", other_camera, target); }).find("made with another camera"),
            std::string::npos);
  EXPECT_EQ(target.size(), 1u);  // nothing was loaded by the refused files
  EXPECT_TRUE(target.maps()[0].keyframes().empty());
}

// The FNV-1a checksum map files end with (map_file.cpp), to build a file of an older version here.
std::uint64_t fnv1a(const std::string& data) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : data) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// A version-1 file (before loop edges) still loads: the same map without its loop edges.
TEST(MapFile, Version1FilesLoadWithoutLoopEdges) {
  TempDir dir;
  Atlas atlas;
  atlas.active().add_keyframe(keyframe(0, 0.0));  // one keyframe, no points, no loop edges
  save_atlas(atlas, kContext, dir / "v2.spmap");
  const std::string v2 = bytes(dir / "v2.spmap");
  // The end of a version-2 file of this atlas: ... keyframe, its loop-edge count (u64 0), the
  // point count (u64 0), the checksum (u64). Version 1 had no loop-edge count.
  const std::size_t loop_count_at = v2.size() - 3 * sizeof(std::uint64_t);
  std::string v1 = v2.substr(0, loop_count_at) + v2.substr(loop_count_at + 8, 8);
  v1[8] = 1;
  const std::uint64_t checksum = fnv1a(v1);
  v1.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
  write(dir / "v1.spmap", v1);
  Atlas loaded;
  load_atlas(dir / "v1.spmap", kContext, loaded);
  ASSERT_EQ(loaded.maps()[0].keyframes().size(), 1u);
  EXPECT_TRUE(loaded.maps()[0].keyframes().at(0).loop_edges.empty());
  save_atlas(loaded, kContext, dir / "again.spmap");
  EXPECT_EQ(bytes(dir / "again.spmap"), v2);  // saved again: the current version
}

// An entity id at or beyond the map's next id (a file written by something else) is refused by
// name: the map indexes its entities by id, and such an id would name no slot.
TEST(MapFile, AnIdBeyondTheMapsNextIdIsRefused) {
  TempDir dir;
  Atlas atlas;
  atlas.active().add_keyframe(keyframe(0, 0.0));  // keyframe 0; next ids: keyframe 1, point 0
  save_atlas(atlas, kContext, dir / "good.spmap");
  std::string bad = bytes(dir / "good.spmap");
  // map count 1, active map 0, next keyframe id 1, next point id 0, keyframe count 1, keyframe id 0
  const std::int64_t fields[] = {1, 0, 1, 0, 1, 0};
  const std::string pattern(reinterpret_cast<const char*>(fields), sizeof fields);
  const std::size_t at = bad.find(pattern);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(bad.find(pattern, at + 1), std::string::npos);
  bad[at + 16] = 0;  // next keyframe id 0: keyframe 0 is beyond it
  bad = bad.substr(0, bad.size() - sizeof(std::uint64_t));
  const std::uint64_t checksum = fnv1a(bad);
  bad.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
  write(dir / "bad.spmap", bad);
  Atlas target;
  const std::string error = error_of([&] { load_atlas(dir / "bad.spmap", kContext, target); });
  EXPECT_NE(error.find("keyframe id 0 outside 0..-1"), std::string::npos) << error;
}

}  // namespace
}  // namespace sp
