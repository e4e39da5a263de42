#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/frame_stream.h"
#include "support/temp_dir.h"

namespace sp {
namespace {

using sp::testing::TempDir;

constexpr StreamCamera kCamera{640, 480, 525.0, 525.0, 319.5, 239.5};

FrameView sample_view(std::size_t index) {
  FrameView view;
  view.index = index;
  view.stamp = Timestamp::from_nanoseconds(1'000'000'000);
  view.state = "OK";
  view.T_wc = se3_from_translation_quaternion({1.0, 2.0, 3.0}, Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0));
  view.keypoints = {cv::KeyPoint(cv::Point2f(5.0F, 6.0F), 31.0F)};
  view.points = {7};
  view.positions = {{0.1234, -0.5, 2.0}};
  view.mask = cv::Mat::zeros(3, 8, CV_8UC1);
  view.mask.row(1).colRange(2, 5).setTo(255);
  view.mask.at<unsigned char>(2, 7) = 255;
  view.keyframe = 4;
  return view;
}

// A bound receiving socket (what `stillpoint view --live` is).
class Receiver {
 public:
  explicit Receiver(const std::filesystem::path& path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0) << std::strerror(errno);
  }
  ~Receiver() { ::close(fd_); }
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;
  nlohmann::json next() {
    std::vector<char> buffer(1 << 20);
    const ssize_t size = ::recv(fd_, buffer.data(), buffer.size(), 0);
    return nlohmann::json::parse(std::string(buffer.data(), static_cast<std::size_t>(size)));
  }

 private:
  int fd_ = -1;
};

TEST(FrameStream, ARecordCarriesPoseKeypointsPointsMaskRunsAndCamera) {
  const nlohmann::json record = nlohmann::json::parse(stream_record(sample_view(3), kCamera));
  EXPECT_EQ(record["format"], "stillpoint-stream");
  EXPECT_EQ(record["version"], kStreamVersion);
  EXPECT_EQ(record["type"], "frame");
  EXPECT_EQ(record["frame"], 3);
  EXPECT_EQ(record["state"], "OK");
  EXPECT_EQ(record["pose"], nlohmann::json({1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0}));  // t, then q xyzw
  EXPECT_EQ(record["camera"], nlohmann::json({640, 480, 525.0, 525.0, 319.5, 239.5}));
  EXPECT_EQ(record["point"], nlohmann::json({7}));
  EXPECT_EQ(record["positions"], nlohmann::json({0.123, -0.5, 2.0}));  // to the millimetre
  EXPECT_EQ(record["mask_size"], nlohmann::json({8, 3}));
  EXPECT_EQ(record["mask_runs"], nlohmann::json({1, 2, 3, 2, 7, 1}));  // [row, first column, length]...
  EXPECT_EQ(record["keyframe"], 4);
}

TEST(FrameStream, DeliversEveryRecordToAReceiverThatReads) {
  TempDir dir;
  Receiver receiver(dir / "live.sock");
  FrameStream stream(dir / "live.sock", kCamera);
  for (std::size_t i = 0; i < 3; ++i) {
    stream.send(sample_view(i));
    EXPECT_EQ(receiver.next()["frame"], i);
  }
  stream.finish(3);
  const nlohmann::json end = receiver.next();
  EXPECT_EQ(end["type"], "end");
  EXPECT_EQ(end["frames"], 3);
  EXPECT_EQ(stream.counts().sent, 4U);
  EXPECT_EQ(stream.counts().dropped, 0U);
}

TEST(FrameStream, DropsAndCountsWithoutWaitingWhenTheReceiverIsAbsentOrDoesNotRead) {
  TempDir dir;
  FrameStream absent(dir / "nobody.sock", kCamera);
  absent.send(sample_view(0));
  EXPECT_EQ(absent.counts().sent, 0U);
  EXPECT_EQ(absent.counts().dropped, 1U);

  Receiver idle(dir / "idle.sock");  // bound, never read: its queue fills up
  FrameStream stream(dir / "idle.sock", kCamera);
  constexpr std::size_t kRecords = 500;
  for (std::size_t i = 0; i < kRecords; ++i) stream.send(sample_view(i));  // returns at once every time
  EXPECT_GT(stream.counts().sent, 0U);
  EXPECT_GT(stream.counts().dropped, 0U);
  EXPECT_EQ(stream.counts().sent + stream.counts().dropped, kRecords);
}

TEST(FrameStream, ASocketPathTooLongForUnixSocketsIsAnErrorNamingIt) {
  const std::filesystem::path path = "/tmp/" + std::string(200, 'x') + ".sock";
  try {
    FrameStream stream(path, kCamera);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Unix socket path"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sp
