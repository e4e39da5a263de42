#pragma once
// Errors thrown by the library. Library code never exits; app/ turns these into one message and a
// non-zero exit code.
#include <stdexcept>
#include <string>

namespace sp {

// Base of every error Stillpoint throws on purpose; what() is a complete, user-facing message.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A configuration file (or options struct) failed validation; the message lists every problem.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// A dataset folder or one of its files is missing, unreadable or inconsistent.
class DatasetError : public Error {
 public:
  using Error::Error;
};

}  // namespace sp
