#include "core/issues.h"

#include <sstream>

#include "core/error.h"

namespace sp {

void Issues::add(std::string key, std::string value, std::string expected, int line) {
  items_.push_back({std::move(key), std::move(value), std::move(expected), line, false});
}

void Issues::add_message(std::string key, std::string message, int line) {
  items_.push_back({std::move(key), "", std::move(message), line, true});
}

std::string Issues::format(const std::string& source) const {
  std::ostringstream out;
  out << source << ": " << items_.size() << (items_.size() == 1 ? " problem" : " problems") << ":";
  for (const Issue& issue : items_) {
    out << "\n  ";
    if (issue.line > 0) out << "line " << issue.line << ": ";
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
