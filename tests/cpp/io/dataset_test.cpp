#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "io/frame_source.h"
#include "support/fixture_datasets.h"

namespace sp {
namespace {

using namespace sp::testing;
namespace fs = std::filesystem;

IndexOptions with_policy(BadFramePolicy policy) {
  IndexOptions options;
  options.on_bad_frame = policy;
  return options;
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "";
}

TEST(Dataset, ReadsEachLayout) {
  TempDir dir;
  write_tum_fixture(dir / "tum", 5);
  write_euroc_fixture(dir / "euroc", 4);
  write_kitti_fixture(dir / "kitti", 3);
  write_stillpoint_fixture(dir / "own", 6);
  write_monocular_fixture(dir / "mono", 4);
  struct Case {
    const char* name;
    const char* layout;
    SensorType sensor;
    std::size_t frames;
    bool groundtruth;
  };
  for (const Case& c :
       {Case{"tum", "tum", SensorType::Rgbd, 5, true}, Case{"euroc", "euroc", SensorType::Stereo, 4, false},
        Case{"kitti", "kitti", SensorType::Stereo, 3, false}, Case{"own", "stillpoint", SensorType::Stereo, 6, true},
        Case{"mono", "stillpoint", SensorType::Monocular, 4, false}}) {
    const DatasetIndex index = index_dataset(dir / c.name, IndexOptions{});
    EXPECT_EQ(index.layout, c.layout);
    EXPECT_EQ(index.sensor, c.sensor) << c.name;
    EXPECT_EQ(index.frames.size(), c.frames) << c.name;
    EXPECT_EQ(index.groundtruth.has_value(), c.groundtruth) << c.name;
    const FrameSource source(index, cv::Size(kFixtureWidth, kFixtureHeight));
    FrameReader reader(source, BadFramePolicy::Stop);
    std::size_t count = 0;
    while (auto frame = reader.next()) {
      EXPECT_EQ(frame->image.size(), cv::Size(kFixtureWidth, kFixtureHeight));
      if (c.sensor == SensorType::Rgbd) {
        EXPECT_EQ(frame->depth.type(), CV_16UC1);
        EXPECT_EQ(frame->image.type(), CV_8UC3);
      } else if (c.sensor == SensorType::Stereo) {
        EXPECT_EQ(frame->right.size(), frame->image.size());
      } else {
        EXPECT_TRUE(frame->depth.empty() && frame->right.empty()) << "a monocular frame has one image";
      }
      ++count;
    }
    EXPECT_EQ(count, c.frames) << c.name;
  }
}

TEST(Dataset, TumFramesCarryExactStampsAndPixels) {
  TempDir dir;
  write_tum_fixture(dir.path(), 3);
  const FrameSource source(index_dataset(dir.path(), IndexOptions{}), cv::Size());
  const Frame frame = source.load(2);
  EXPECT_EQ(format_seconds(frame.stamp), stamp_text(2) + "000");
  EXPECT_EQ(cv::norm(frame.image, fixture_colour(2), cv::NORM_INF), 0.0);
  EXPECT_EQ(frame.depth.at<std::uint16_t>(3, 4), 5020);
  EXPECT_EQ(frame.image.size(), cv::Size(kFixtureWidth, kFixtureHeight));
  EXPECT_NEAR(source.duration_seconds(), 2.0 / 30.0, 1e-6);
}

TEST(Dataset, GreedyAssociationPairsEachStampOnce) {
  auto ts = [](std::vector<double> seconds) {
    std::vector<Timestamp> out;
    for (double s : seconds) out.push_back(Timestamp::from_seconds(s));
    return out;
  };
  // rgb 1.000 is closest to depth 1.004, rgb 1.010 then takes 1.016 (1.004 is used); 2.0 has none.
  const auto pairs = associate_stamps(ts({1.000, 1.010, 2.0}), ts({1.004, 1.016, 1.5}), 0.02);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (std::pair<std::size_t, std::size_t>{0, 0}));
  EXPECT_EQ(pairs[1], (std::pair<std::size_t, std::size_t>{1, 1}));
}

TEST(Dataset, TumAssociationFileAndTolerance) {
  TempDir dir;
  write_tum_fixture(dir.path(), 4);
  IndexOptions tight;
  tight.association_max_dt = 0.001;  // depth is 5 ms after rgb: nothing pairs
  EXPECT_NE(error_of([&] { index_dataset(dir.path(), tight); }).find("have no depth image within"), std::string::npos);
  std::ofstream assoc(dir / "assoc.txt");
  assoc << stamp_text(0) << " rgb/" << stamp_text(0) << ".png " << stamp_text(0, 0.005) << " depth/"
        << stamp_text(0, 0.005) << ".png\n";
  assoc.close();
  IndexOptions with_file;
  with_file.association_file = dir / "assoc.txt";
  EXPECT_EQ(index_dataset(dir.path(), with_file).frames.size(), 1u);
}

// Official TUM and Bonn sequences have colour frames without a depth partner: they are left out
// (as associate.py does) under either policy, counted and named once; depth files that nothing
// pairs with need not exist; an association list in the folder is named but not used.
TEST(Dataset, TumColourFramesWithoutDepthAreLeftOutAndNamed) {
  TempDir dir;
  write_tum_fixture(dir.path(), 8);
  {
    std::ofstream rgb(dir / "rgb.txt", std::ios::app), depth(dir / "depth.txt", std::ios::app);
    for (int i : {8, 9}) {  // colour frames with no depth within 20 ms
      const std::string t = stamp_text(i, 0.5);
      cv::imwrite((dir / "rgb" / (t + ".png")).string(), fixture_colour(i));
      rgb << t << " rgb/" << t << ".png\n";
    }
    depth << stamp_text(30, 1.0) << " depth/never-written.png\n";  // pairs with nothing, does not exist
  }
  std::ofstream(dir / "associations.txt") << "# unused\n";
  for (BadFramePolicy policy : {BadFramePolicy::Stop, BadFramePolicy::Skip}) {
    const DatasetIndex index = index_dataset(dir.path(), with_policy(policy));
    EXPECT_EQ(index.frames.size(), 8u);
    ASSERT_EQ(index.unpaired.size(), 2u);
    EXPECT_TRUE(index.problems.empty());
    const std::string note = describe_unpaired(index);
    EXPECT_NE(note.find("2 of 10 colour frames"), std::string::npos) << note;
    EXPECT_NE(note.find(stamp_text(8, 0.5).substr(0, 10)), std::string::npos) << note;
    const std::string lists = describe_association_lists(index);
    EXPECT_NE(lists.find("--association " + (dir / "associations.txt").string()), std::string::npos) << lists;
  }
  // A missing *paired* file is still a bad frame.
  fs::remove(dir / "rgb" / (stamp_text(3) + ".png"));
  EXPECT_NE(error_of([&] { index_dataset(dir.path(), with_policy(BadFramePolicy::Stop)); }).find("does not exist"),
            std::string::npos);
  EXPECT_EQ(index_dataset(dir.path(), with_policy(BadFramePolicy::Skip)).frames.size(), 7u);
}

TEST(Dataset, MissingImageNamesFileAndLineOrIsSkipped) {
  TempDir dir;
  write_tum_fixture(dir.path(), 5);
  fs::remove(dir / ("rgb/" + stamp_text(2) + ".png"));
  const std::string message = error_of([&] { index_dataset(dir.path(), IndexOptions{}); });
  EXPECT_NE(message.find("rgb.txt:5: colour image"), std::string::npos) << message;
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
  const DatasetIndex skipped = index_dataset(dir.path(), with_policy(BadFramePolicy::Skip));
  EXPECT_EQ(skipped.frames.size(), 4u);
  ASSERT_EQ(skipped.problems.size(), 1u);
}

TEST(Dataset, UnsortedAndDuplicateTimestampsAreReported) {
  TempDir dir;
  write_tum_fixture(dir.path(), 5);
  // Line 6 (frame 3) repeats line 5's stamp and file (frame 2).
  replace_line(dir / "rgb.txt", 6, stamp_text(2) + " rgb/" + stamp_text(2) + ".png");
  const std::string message = error_of([&] { index_dataset(dir.path(), IndexOptions{}); });
  EXPECT_NE(message.find("rgb.txt:6"), std::string::npos) << message;
  EXPECT_NE(message.find("duplicate"), std::string::npos) << message;
  EXPECT_EQ(index_dataset(dir.path(), with_policy(BadFramePolicy::Skip)).frames.size(), 4u);

  TempDir other;
  write_stillpoint_fixture(other.path(), 4);
  replace_line(other / "frames.txt", 4,
               stamp_text(0, -1.0) + " left/" + stamp_text(2) + ".png right/" + stamp_text(2) + ".png");
  const std::string earlier = error_of([&] { index_dataset(other.path(), IndexOptions{}); });
  EXPECT_NE(earlier.find("frames.txt:4: timestamp"), std::string::npos) << earlier;
  EXPECT_NE(earlier.find("is earlier than"), std::string::npos) << earlier;
}

TEST(Dataset, CorruptWrongSizeAndEightBitDepthNeverReachTheCaller) {
  TempDir dir;
  write_tum_fixture(dir.path(), 4);
  std::ofstream(dir / ("rgb/" + stamp_text(0) + ".png")) << "not a png";
  cv::imwrite((dir / ("rgb/" + stamp_text(1) + ".png")).string(), cv::Mat(10, 10, CV_8UC3, cv::Scalar(1)));
  cv::imwrite((dir / ("depth/" + stamp_text(2, 0.005) + ".png")).string(),
              cv::Mat(kFixtureHeight, kFixtureWidth, CV_8UC1, cv::Scalar(7)));
  const FrameSource source(index_dataset(dir.path(), IndexOptions{}), cv::Size(kFixtureWidth, kFixtureHeight));
  EXPECT_NE(error_of([&] { source.load(0); }).find("cannot be decoded"), std::string::npos);
  EXPECT_NE(error_of([&] { source.load(1); }).find("image is 10x10, expected 64x48"), std::string::npos);
  const std::string depth = error_of([&] { source.load(2); });
  EXPECT_NE(depth.find("expected a 16-bit single-channel depth image, got 8-bit"), std::string::npos) << depth;
  EXPECT_NE(depth.find("rgb.txt:5"), std::string::npos) << depth;

  FrameReader stop(source, BadFramePolicy::Stop);
  EXPECT_THROW(stop.next(), DatasetError);
  FrameReader skip(source, BadFramePolicy::Skip);
  const auto good = skip.next();
  ASSERT_TRUE(good.has_value());
  EXPECT_EQ(good->index, 3u);
  EXPECT_FALSE(skip.next().has_value());
  EXPECT_EQ(skip.skipped().size(), 3u);
}

TEST(Dataset, StrideReadsEveryNthFrameWithItsOwnStampAndSkipsBadOnesInPlace) {
  TempDir dir;
  write_tum_fixture(dir.path(), 10);
  const FrameSource source(index_dataset(dir.path(), IndexOptions{}), cv::Size(kFixtureWidth, kFixtureHeight));
  const auto indices = [&](FrameSelection selection, BadFramePolicy policy = BadFramePolicy::Stop) {
    FrameReader reader(source, policy, selection);
    std::vector<std::size_t> read;
    while (const auto frame = reader.next()) {
      EXPECT_EQ(frame->stamp, source.index().frames[frame->index].stamp);
      read.push_back(frame->index);
    }
    return read;
  };
  EXPECT_EQ(indices({0, SIZE_MAX, 3}), (std::vector<std::size_t>{0, 3, 6, 9}));
  EXPECT_EQ(indices({1, SIZE_MAX, 4}), (std::vector<std::size_t>{1, 5, 9}));
  EXPECT_EQ(indices({2, 2, 3}), (std::vector<std::size_t>{2, 5}));
  EXPECT_EQ(indices({0, SIZE_MAX, 100}), (std::vector<std::size_t>{0}));
  EXPECT_EQ(indices({0, SIZE_MAX, SIZE_MAX}), (std::vector<std::size_t>{0}));
  EXPECT_NE(error_of([&] {
              FrameReader(source, BadFramePolicy::Stop, {0, SIZE_MAX, 0});
            }).find("stride must be at least 1"),
            std::string::npos);

  std::ofstream(dir / ("rgb/" + stamp_text(3) + ".png")) << "not a png";
  EXPECT_EQ(indices({0, SIZE_MAX, 3}, BadFramePolicy::Skip), (std::vector<std::size_t>{0, 6, 9}));
}

TEST(Dataset, StereoMissingRightImageAndMalformedLists) {
  TempDir dir;
  write_euroc_fixture(dir.path(), 3);
  replace_line(dir / "mav0/cam1/data.csv", 3, "1403715273312142976,missing.png");
  const std::string missing = error_of([&] { index_dataset(dir.path(), IndexOptions{}); });
  EXPECT_NE(missing.find("right image"), std::string::npos) << missing;
  EXPECT_NE(missing.find("does not exist"), std::string::npos) << missing;
  replace_line(dir / "mav0/cam1/data.csv", 3, "# removed");
  const std::string unmatched = error_of([&] { index_dataset(dir.path(), IndexOptions{}); });
  EXPECT_NE(unmatched.find("mav0/cam0/data.csv:3: no cam1 (right) image"), std::string::npos) << unmatched;

  TempDir kitti;
  write_kitti_fixture(kitti.path(), 3);
  replace_line(kitti / "times.txt", 2, "zero");
  EXPECT_NE(error_of([&] { index_dataset(kitti.path(), IndexOptions{}); }).find("times.txt:2"), std::string::npos);
}

TEST(Dataset, MonocularListsNameTheirOneImage) {
  TempDir dir;
  write_monocular_fixture(dir.path(), 3);
  replace_line(dir / "frames.txt", 3, stamp_text(1) + " rgb/missing.png");
  const std::string missing = error_of([&] { index_dataset(dir.path(), IndexOptions{}); });
  EXPECT_NE(missing.find("frames.txt:3: camera image"), std::string::npos) << missing;
  EXPECT_NE(missing.find("does not exist"), std::string::npos) << missing;
  replace_line(dir / "frames.txt", 3, stamp_text(1) + " rgb/a.png rgb/b.png");
  const std::string three = error_of([&] { index_dataset(dir.path(), IndexOptions{}); });
  EXPECT_NE(three.find("frames.txt:3: expected 'timestamp image_file' (a monocular dataset)"), std::string::npos)
      << three;
}

TEST(Dataset, UnknownFolderEmptyListAndBadManifest) {
  TempDir dir;
  EXPECT_NE(error_of([&] { index_dataset(dir.path(), IndexOptions{}); }).find("not a dataset folder"),
            std::string::npos);
  EXPECT_NE(error_of([&] { index_dataset(dir / "absent", IndexOptions{}); }).find("no such dataset folder"),
            std::string::npos);
  dir.write("rgb.txt", "# nothing\n");
  dir.write("depth.txt", "# nothing\n");
  EXPECT_NE(error_of([&] { index_dataset(dir.path(), IndexOptions{}); }).find("no usable frames"), std::string::npos);
  TempDir own;
  write_stillpoint_fixture(own.path(), 2);
  own.write("dataset.yaml", "format: something-else\nsensor: sterio\n");
  try {
    index_dataset(own.path(), IndexOptions{});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor = 'sterio'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("format = 'something-else'"), std::string::npos) << e.what();
  }
}

// The real sequences in ../shared, when present.
TEST(Dataset, RealSequencesIndexAndDecode) {
  const fs::path tum = shared_dir() / "datasets" / "tum_fr1_rpy_first100";
  const fs::path euroc = shared_dir() / "datasets" / "euroc_V1_01_easy_micro";
  const fs::path bonn = shared_dir() / "datasets" / "bonn_crowd_busy100";
  if (!fs::is_directory(tum) || !fs::is_directory(euroc) || !fs::is_directory(bonn)) {
    GTEST_SKIP() << "real sequences not found under " << shared_dir() << "/datasets";
  }
  const FrameSource tum_source(index_dataset(tum, IndexOptions{}), cv::Size(640, 480));
  EXPECT_EQ(tum_source.size(), 100u);
  EXPECT_NEAR(tum_source.duration_seconds(), 3.297, 0.01);
  EXPECT_TRUE(tum_source.index().groundtruth.has_value());
  EXPECT_EQ(tum_source.load(99).depth.type(), CV_16UC1);

  IndexOptions with_file;
  with_file.association_file = tum / "rgbd_assoc.txt";
  const DatasetIndex from_file = index_dataset(tum, with_file);
  const DatasetIndex by_time = index_dataset(tum, IndexOptions{});
  ASSERT_EQ(from_file.frames.size(), by_time.frames.size());
  for (std::size_t i = 0; i < by_time.frames.size(); ++i) {
    EXPECT_EQ(from_file.frames[i].secondary, by_time.frames[i].secondary) << i;  // same as associate.py
  }

  const FrameSource euroc_source(index_dataset(euroc, IndexOptions{}), cv::Size(752, 480));
  EXPECT_EQ(euroc_source.size(), 95u);
  EXPECT_EQ(euroc_source.index().sensor, SensorType::Stereo);
  EXPECT_EQ(euroc_source.load(94).right.type(), CV_8UC1);

  EXPECT_EQ(index_dataset(bonn, IndexOptions{}).frames.size(), 100u);
}

}  // namespace
}  // namespace sp
