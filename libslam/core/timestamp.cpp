#include "core/timestamp.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>

namespace sp {

namespace {
constexpr std::int64_t kNsPerSecond = 1'000'000'000;
constexpr int kMaxDecimals = 9;

bool all_digits(const std::string& text) {
  if (text.empty()) return false;
  for (char c : text) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  }
  return true;
}
}  // namespace

Timestamp Timestamp::from_seconds(double seconds) {
  return Timestamp{static_cast<std::int64_t>(std::llround(seconds * 1e9))};
}

std::optional<Timestamp> parse_seconds(const std::string& text) {
  const std::size_t dot = text.find('.');
  const std::string whole = text.substr(0, dot);
  std::string fraction = dot == std::string::npos ? "" : text.substr(dot + 1);
  if (!all_digits(whole) || (dot != std::string::npos && !fraction.empty() && !all_digits(fraction))) {
    return std::nullopt;
  }
  if (whole.size() > 10 || fraction.size() > kMaxDecimals) return std::nullopt;
  fraction.resize(kMaxDecimals, '0');
  return Timestamp{std::stoll(whole) * kNsPerSecond + std::stoll(fraction)};
}

std::optional<Timestamp> parse_nanoseconds(const std::string& text) {
  if (!all_digits(text) || text.size() > 19) return std::nullopt;
  return Timestamp{std::stoll(text)};
}

std::string format_seconds(Timestamp t) {
  char buffer[40];
  const std::int64_t whole = t.ns / kNsPerSecond;
  const std::int64_t fraction = t.ns % kNsPerSecond;
  std::snprintf(buffer, sizeof(buffer), "%lld.%09lld", static_cast<long long>(whole), static_cast<long long>(fraction));
  return buffer;
}

}  // namespace sp
