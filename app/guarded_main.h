#pragma once
// The one place where Stillpoint's executables exit: parse the command line, run, and turn an
// sp::Error into one clear message and exit code 1 (usage errors: 2). The library only throws.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <string>

#include "core/error.h"

namespace sp::app {

inline constexpr int kExitUsage = 2;
inline constexpr int kExitFailure = 1;

template <class Run>
int guarded_main(const std::string& program, CLI::App& app, int argc, char** argv, Run&& run) {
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
  }
}

}  // namespace sp::app
