#pragma once
// Small datasets of every layout, written by the tests themselves, plus ways to break them.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "support/temp_dir.h"

namespace sp::testing {

inline constexpr int kFixtureWidth = 64;
inline constexpr int kFixtureHeight = 48;

inline cv::Mat fixture_colour(int seed) {
  cv::Mat image(kFixtureHeight, kFixtureWidth, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(seed) + 1);
  rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  return image;
}

inline cv::Mat fixture_depth(int seed) {
  return cv::Mat(kFixtureHeight, kFixtureWidth, CV_16UC1, cv::Scalar(5000 + 10 * seed));
}

inline std::string stamp_text(int i, double offset = 0.0) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6f", 1000.0 + i / 30.0 + offset);
  return buffer;
}

// TUM layout: rgb.txt, depth.txt (depth stamps 5 ms after rgb), groundtruth.txt.
inline void write_tum_fixture(const std::filesystem::path& root, int frames) {
  std::filesystem::create_directories(root / "rgb");
  std::filesystem::create_directories(root / "depth");
  std::ofstream rgb(root / "rgb.txt"), depth(root / "depth.txt"), gt(root / "groundtruth.txt");
  rgb << "# color images\n# timestamp filename\n";
  depth << "# depth maps\n# timestamp filename\n";
  for (int i = 0; i < frames; ++i) {
    const std::string t_rgb = stamp_text(i), t_depth = stamp_text(i, 0.005);
    cv::imwrite((root / "rgb" / (t_rgb + ".png")).string(), fixture_colour(i));
    cv::imwrite((root / "depth" / (t_depth + ".png")).string(), fixture_depth(i));
    rgb << t_rgb << " rgb/" << t_rgb << ".png\n";
    depth << t_depth << " depth/" << t_depth << ".png\n";
    gt << t_rgb << " " << 0.1 * i << " 0 0 0 0 0 1\n";
  }
}

// EuRoC layout: mav0/cam0, mav0/cam1 with data.csv (ns stamps), grey images.
inline void write_euroc_fixture(const std::filesystem::path& root, int frames) {
  for (const char* cam : {"cam0", "cam1"}) {
    const auto dir = root / "mav0" / cam;
    std::filesystem::create_directories(dir / "data");
    std::ofstream csv(dir / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int i = 0; i < frames; ++i) {
      const std::string ns = std::to_string(1403715273262142976LL + 50000000LL * i);
      cv::Mat grey;
      cv::extractChannel(fixture_colour(i), grey, 0);
      cv::imwrite((dir / "data" / (ns + ".png")).string(), grey);
      csv << ns << "," << ns << ".png\n";
    }
  }
}

// KITTI odometry layout: times.txt, image_0/, image_1/.
inline void write_kitti_fixture(const std::filesystem::path& root, int frames) {
  std::filesystem::create_directories(root / "image_0");
  std::filesystem::create_directories(root / "image_1");
  std::ofstream times(root / "times.txt");
  for (int i = 0; i < frames; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    cv::Mat grey;
    cv::extractChannel(fixture_colour(i), grey, 1);
    cv::imwrite((root / "image_0" / name).string(), grey);
    cv::imwrite((root / "image_1" / name).string(), grey);
    char stamp[32];
    std::snprintf(stamp, sizeof(stamp), "%e", i * 0.103);
    times << stamp << "\n";
  }
}

// Our own layout: dataset.yaml + frames.txt, stereo.
inline void write_stillpoint_fixture(const std::filesystem::path& root, int frames) {
  std::filesystem::create_directories(root / "left");
  std::filesystem::create_directories(root / "right");
  std::ofstream(root / "dataset.yaml") << "format: stillpoint-dataset\nversion: 1\nsensor: stereo\n"
                                          "frames: frames.txt\ngroundtruth: groundtruth.txt\n";
  std::ofstream list(root / "frames.txt"), gt(root / "groundtruth.txt");
  list << "# timestamp left right\n";
  for (int i = 0; i < frames; ++i) {
    const std::string t = stamp_text(i);
    cv::imwrite((root / "left" / (t + ".png")).string(), fixture_colour(i));
    cv::imwrite((root / "right" / (t + ".png")).string(), fixture_colour(i + 100));
    list << t << " left/" << t << ".png right/" << t << ".png\n";
    gt << t << " 0 0 " << 0.05 * i << " 0 0 0 1\n";
  }
}

// Our own layout, monocular: dataset.yaml + frames.txt "timestamp image".
inline void write_monocular_fixture(const std::filesystem::path& root, int frames) {
  std::filesystem::create_directories(root / "rgb");
  std::ofstream(root / "dataset.yaml") << "format: stillpoint-dataset\nversion: 1\nsensor: monocular\n"
                                          "frames: frames.txt\n";
  std::ofstream list(root / "frames.txt");
  list << "# timestamp image\n";
  for (int i = 0; i < frames; ++i) {
    const std::string t = stamp_text(i);
    cv::imwrite((root / "rgb" / (t + ".png")).string(), fixture_colour(i));
    list << t << " rgb/" << t << ".png\n";
  }
}

// Replaces line `line` (1-based) of a text file.
inline void replace_line(const std::filesystem::path& file, int line, const std::string& text) {
  std::ifstream in(file);
  std::string all, current;
  for (int n = 1; std::getline(in, current); ++n) all += (n == line ? text : current) + "\n";
  in.close();
  std::ofstream(file) << all;
}

}  // namespace sp::testing
