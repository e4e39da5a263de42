#pragma once
// Timestamps as integer nanoseconds, parsed exactly from decimal text, so that writing a trajectory
// reproduces the dataset's stamps digit for digit (a double loses nanoseconds at 1.4e9 s).
#include <cstdint>
#include <optional>
#include <string>

namespace sp {

struct Timestamp {
  std::int64_t ns = 0;

  static Timestamp from_seconds(double seconds);
  static Timestamp from_nanoseconds(std::int64_t nanoseconds) { return Timestamp{nanoseconds}; }
  double seconds() const { return static_cast<double>(ns) * 1e-9; }

  friend bool operator<(Timestamp a, Timestamp b) { return a.ns < b.ns; }
  friend bool operator==(Timestamp a, Timestamp b) { return a.ns == b.ns; }
  friend bool operator!=(Timestamp a, Timestamp b) { return a.ns != b.ns; }
};

// Parses "1305031229.528748" (seconds, up to 9 decimals) exactly; nullopt when it is not a
// non-negative decimal number.
std::optional<Timestamp> parse_seconds(const std::string& text);
// Parses an integer count of nanoseconds ("1403715273262142976").
std::optional<Timestamp> parse_nanoseconds(const std::string& text);
// Seconds with 9 decimals: "1305031229.528748000".
std::string format_seconds(Timestamp t);

}  // namespace sp
