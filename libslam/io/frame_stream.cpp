#include "io/frame_stream.h"

#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/error.h"

namespace sp {
namespace {

sockaddr_un address_of(const std::filesystem::path& path) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  const std::string text = path.string();
  if (text.empty() || text.size() >= sizeof(address.sun_path)) {
    throw Error("--stream " + text + ": a Unix socket path must have 1 to " +
                std::to_string(sizeof(address.sun_path) - 1) + " characters");
  }
  std::memcpy(address.sun_path, text.c_str(), text.size() + 1);
  return address;
}

// The receiver is absent, gone, or not keeping up: the record is dropped, not waited for.
bool receiver_not_ready(int error) {
  return error == EAGAIN || error == EWOULDBLOCK || error == ECONNREFUSED || error == ENOENT || error == ENOBUFS;
}

}  // namespace

FrameStream::FrameStream(std::filesystem::path socket, const StreamCamera& camera)
    : path_(std::move(socket)), camera_(camera) {
  address_of(path_);  // checks the path first
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw Error("--stream " + path_.string() + ": cannot create a socket: " + std::strerror(errno));
}

FrameStream::~FrameStream() {
  if (fd_ >= 0) ::close(fd_);
}

void FrameStream::send_text(const std::string& text) {
  const sockaddr_un address = address_of(path_);
  const ssize_t sent = ::sendto(fd_, text.data(), text.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&address), sizeof(address));
  if (sent == static_cast<ssize_t>(text.size())) {
    ++counts_.sent;
    return;
  }
  const int error = errno;
  ++counts_.dropped;
  if (sent < 0 && receiver_not_ready(error)) return;
  if (!warned_) {
    spdlog::warn("--stream {}: a record of {} bytes was not sent ({}); such records are dropped", path_.string(),
                 text.size(), sent < 0 ? std::strerror(error) : "partly sent");
    warned_ = true;
  }
}

void FrameStream::finish(std::size_t frames) { send_text(stream_end_record(frames, counts_.dropped)); }

}  // namespace sp
