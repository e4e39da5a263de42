#pragma once
// Collects every problem found while validating options, so a user sees them all at once.
#include <string>
#include <vector>

namespace sp {

struct Issue {
  std::string key;       // full key path, e.g. "camera.fx"
  std::string value;     // the offending value as written ("" when the key is missing)
  std::string expected;  // what would have been accepted
  int line = 0;          // 1-based line in the source file, 0 when unknown
  bool literal = false;  // `expected` is a complete message ("unknown key ...") rather than a value
  std::string origin;    // where the value came from when not the file, e.g. "--set"
};

class Issues {
 public:
  // "<key> = '<value>': expected <expected>"
  void add(std::string key, std::string value, std::string expected, int line = 0);
  // "<key>: <message>" for problems that are not about a value (missing or unknown keys).
  void add_message(std::string key, std::string message, int line = 0);
  // Marks issues about `key` (or keys below it) as coming from `origin` instead of a file line.
  void set_origin(const std::string& key, const std::string& origin);
  bool empty() const { return items_.empty(); }
  std::size_t size() const { return items_.size(); }
  const std::vector<Issue>& items() const { return items_; }

  // One message listing all issues: "<source>: 3 problems:\n  line 4: camera.fx = 'abc': expected ...".
  std::string format(const std::string& source) const;
  // Throws ConfigError with format(source) when there is at least one issue.
  void throw_if_any(const std::string& source) const;

 private:
  std::vector<Issue> items_;
};

}  // namespace sp
