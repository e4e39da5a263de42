#pragma once
// `stillpoint-slam --stream SOCKET`: one record per frame (io/frame_view.h: pose, state, keypoints
// and the points they tracked, the mask as row runs, the keyframe), sent as a datagram to a Unix
// socket that a viewer (`stillpoint view --live SOCKET`) has bound. Sending never blocks: while the
// receiver is absent, or its queue is full because it reads too slowly, a record is dropped and
// counted (run.json summary.stream), and tracking goes on at its own pace. A record too large for
// one datagram is dropped the same way, with one warning.
#include <cstddef>
#include <filesystem>
#include <string>

#include "io/frame_view.h"

namespace sp {

struct StreamCounts {
  std::size_t sent = 0;
  std::size_t dropped = 0;
};

class FrameStream {
 public:
  // Throws Error when the socket cannot be created or the path is too long for a Unix socket.
  FrameStream(std::filesystem::path socket, const StreamCamera& camera);
  ~FrameStream();
  FrameStream(const FrameStream&) = delete;
  FrameStream& operator=(const FrameStream&) = delete;

  void send(const FrameView& frame) { send_text(stream_record(frame, camera_)); }
  // The end-of-run record (also best effort).
  void finish(std::size_t frames);
  const StreamCounts& counts() const { return counts_; }
  const std::filesystem::path& socket() const { return path_; }

 private:
  void send_text(const std::string& text);

  std::filesystem::path path_;
  StreamCamera camera_;
  int fd_ = -1;
  StreamCounts counts_;
  bool warned_ = false;
};

}  // namespace sp
