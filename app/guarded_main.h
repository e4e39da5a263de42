#pragma once
// The one place where Stillpoint's executables exit: parse the command line, run, and turn an
// sp::Error into one clear message and exit code 1 (usage errors: 2). The library only throws.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <charconv>
#include <exception>
#include <iostream>
#include <string>

#include "core/error.h"

namespace sp::app {

inline constexpr int kExitUsage = 2;
inline constexpr int kExitFailure = 1;

// The one logger of the executables and the library: spdlog's default logger, writing to stderr
// (stdout carries results), at the level --log-level sets.
inline void use_stderr_logger(const std::string& program) {
  spdlog::set_default_logger(spdlog::stderr_color_mt(program));
  spdlog::set_pattern("[%H:%M:%S.%e] [%l] %v");
}

// --log-level, shared by the executables; applied by set_log_level before the run.
inline void add_log_level_option(CLI::App& app, std::string& level) {
  app.add_option("--log-level", level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
}
inline void set_log_level(const std::string& level) { spdlog::set_level(spdlog::level::from_str(level)); }

// A whole number of at least `minimum`, with a message that says so (CLI11's PositiveNumber names
// the range of a double instead).
inline CLI::Validator at_least(long long minimum) {
  return CLI::Validator(
      [minimum](std::string& text) -> std::string {
        long long value = 0;
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(text.data(), end, value);
        if (error != std::errc() || stop != end || value < minimum) {
          return "expected a whole number >= " + std::to_string(minimum) + ", got '" + text + "'";
        }
        return {};
      },
      "INT>=" + std::to_string(minimum));
}

template <class Run>
int guarded_main(const std::string& program, CLI::App& app, int argc, char** argv, Run&& run) {
  use_stderr_logger(program);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsage;
  }
  try {
    return run();
  } catch (const sp::Error& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << program << ": internal error: " << e.what() << "\n";
    return kExitFailure;
  } catch (...) {
    std::cerr << program << ": internal error: an exception that is not a std::exception\n";
    return kExitFailure;
  }
}

}  // namespace sp::app
