#pragma once
// The message of the sp::Error an action throws ("no error" when it throws none), for tests that
// check what a user would read.
#include <functional>
#include <string>

#include "core/error.h"

namespace sp::testing {

inline std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace sp::testing
