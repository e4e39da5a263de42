#pragma once
// Atlas files (stillpoint-slam --save-map / --load-map; docs/formats.md, "Map files"): every map
// of an atlas — keyframes with their features, depth, words and map-point references, map points
// with their observations, covisibility, the spanning tree and loop edges — in one versioned binary file,
// with the camera and the vocabulary it was made with and a checksum over everything.
//
// A reader refuses, naming the file: a file that is not a Stillpoint map, a newer format version,
// a truncated or corrupt file (sizes, checksum), and a map made with another vocabulary or another
// camera than the run's (its keyframes' words and poses would be meaningless). Writing is
// deterministic (containers in id order), so save -> load -> save gives the same bytes.
#include <cstdint>
#include <filesystem>

#include "map/map.h"

namespace sp {

inline constexpr char kMapMagic[8] = {'S', 'P', 'M', 'A', 'P', '\0', '\0', '\0'};
// 2: keyframes carry their loop edges (loop closing). Version 1 files load, without loop edges.
inline constexpr std::uint32_t kMapFormatVersion = 2;
inline constexpr std::uint32_t kLoopEdgesSinceVersion = 2;

// What a map depends on besides its own content.
struct MapContext {
  std::uint64_t vocabulary = 0;  // Vocabulary::checksum(), 0: made without a vocabulary
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  double baseline = 0;  // stereo baseline or RGB-D virtual baseline [m]
};

void save_atlas(const Atlas& atlas, const MapContext& context, const std::filesystem::path& path);

// Replaces the atlas's maps with the file's (the active map is the file's); throws sp::Error when
// the file is refused (see above), leaving the atlas unchanged.
void load_atlas(const std::filesystem::path& path, const MapContext& expected, Atlas& atlas);

}  // namespace sp
