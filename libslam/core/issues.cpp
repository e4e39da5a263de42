#include "core/issues.h"

#include <sstream>

#include "core/error.h"

namespace sp {

void Issues::add(std::string key, std::string value, std::string expected, int line) {
  items_.push_back({std::move(key), std::move(value), std::move(expected), line, false, ""});
}

void Issues::add_message(std::string key, std::string message, int line) {
  items_.push_back({std::move(key), "", std::move(message), line, true, ""});
}

namespace {
// True when `inner` is `outer` or a key below it ("a.b" is below "a"; "a[2]" too).
bool is_within(const std::string& inner, const std::string& outer) {
  if (inner == outer) return true;
  return inner.size() > outer.size() && inner.compare(0, outer.size(), outer) == 0 &&
         (inner[outer.size()] == '.' || inner[outer.size()] == '[');
}
}  // namespace

void Issues::set_origin(const std::string& key, const std::string& origin) {
  for (Issue& issue : items_) {
    // An override can cause issues below it (a bad list item) or above it (an unknown section).
    if (is_within(issue.key, key) || is_within(key, issue.key)) {
      issue.line = 0;
      issue.origin = origin;
    }
  }
}

std::string Issues::format(const std::string& source) const {
  std::ostringstream out;
  out << source << ": " << items_.size() << (items_.size() == 1 ? " problem" : " problems") << ":";
  for (const Issue& issue : items_) {
    out << "\n  ";
    if (!issue.origin.empty()) {
      out << "(" << issue.origin << ") ";
    } else if (issue.line > 0) {
      out << "line " << issue.line << ": ";
    }
    out << issue.key;
    if (!issue.value.empty()) out << " = '" << issue.value << "'";
    out << (issue.literal ? ": " : ": expected ") << issue.expected;
  }
  return out.str();
}

void Issues::throw_if_any(const std::string& source) const {
  if (!empty()) throw ConfigError(format(source));
}

}  // namespace sp
