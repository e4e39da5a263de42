#pragma once
// The options mechanism shared by every module.
//
// Each module's options struct is a plain struct with commented defaults and a member template
//
//   template <class Visitor> void visit(Visitor& v) {
//     v("fx", fx, Spec("focal length along x [px]").required().positive());
//     v.section("right", right, "right camera of a raw stereo pair");
//   }
//
// plus `void check(Issues&, const std::string& prefix) const` for constraints that span fields.
// Visitors walk the fields without knowing the struct: io/ reads and prints them as YAML
// (io/yaml_options.h), and `validate()` below applies every Spec to the current values. So a key,
// its type, its doc comment and its range are written down exactly once.
//
// Enums are strings in files: an enum type E provides, found by argument-dependent lookup,
//   const EnumNames<E>& enum_names(E);
// listing each value with its spelling.
#include <filesystem>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/issues.h"

namespace sp {

// A path written in a config file; relative paths are resolved against the file's folder.
struct ConfigPath {
  std::filesystem::path value;
  bool empty() const { return value.empty(); }
};

inline std::string key_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

template <class E>
using EnumNames = std::vector<std::pair<E, const char*>>;

// What a field means and which values it accepts.
class Spec {
 public:
  explicit Spec(const char* doc) : doc_(doc) {}

  Spec& required() {
    required_ = true;
    return *this;
  }
  Spec& min(double lo, bool exclusive = false) {
    min_ = lo;
    min_exclusive_ = exclusive;
    return *this;
  }
  Spec& max(double hi, bool exclusive = false) {
    max_ = hi;
    max_exclusive_ = exclusive;
    return *this;
  }
  Spec& range(double lo, double hi) { return min(lo).max(hi); }
  Spec& positive() { return min(0.0, true); }
  Spec& non_negative() { return min(0.0); }
  Spec& length(std::size_t n) {
    length_ = n;
    return *this;
  }

  const char* doc() const { return doc_; }
  bool is_required() const { return required_; }
  std::optional<std::size_t> exact_length() const { return length_; }

  // "" when value is accepted, otherwise what is expected ("a number > 0", "in [1, 16]").
  std::string number_problem(double value) const;

 private:
  const char* doc_;
  bool required_ = false;
  std::optional<double> min_;
  std::optional<double> max_;
  bool min_exclusive_ = false;
  bool max_exclusive_ = false;
  std::optional<std::size_t> length_;
};

template <class E>
std::string enum_to_string(E value) {
  for (const auto& [candidate, name] : enum_names(E{})) {
    if (candidate == value) return name;
  }
  return "?";
}

template <class E>
std::optional<E> enum_from_string(const std::string& text) {
  for (const auto& [candidate, name] : enum_names(E{})) {
    if (text == name) return candidate;
  }
  return std::nullopt;
}

template <class E>
std::vector<std::string> enum_spellings() {
  std::vector<std::string> out;
  for (const auto& entry : enum_names(E{})) out.emplace_back(entry.second);
  return out;
}

// What is wrong with `value` under `spec` ("" when it is accepted).
template <class T>
std::string spec_problem(const T& value, const Spec& spec) {
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    return spec.number_problem(static_cast<double>(value));
  } else if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<std::string>>) {
    const auto length = spec.exact_length();
    if (length && !value.empty() && value.size() != *length) {
      return "a list of exactly " + std::to_string(*length) + " items (got " + std::to_string(value.size()) + ")";
    }
  }
  return "";
}

// Text of a value for messages.
template <class T>
std::string value_text(const T& value) {
  std::ostringstream out;
  if constexpr (std::is_enum_v<T>) {
    out << enum_to_string(value);
  } else if constexpr (std::is_same_v<T, ConfigPath>) {
    out << value.value.string();
  } else if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<std::string>>) {
    out << value.size() << " items";
  } else {
    out << value;
  }
  return out.str();
}

// Applies every Spec to the values a struct holds now (for options built in code), and each
// section's cross-field check(). Issues are added under `prefix`.
class SpecChecker {
 public:
  SpecChecker(Issues& issues, std::string prefix) : issues_(issues), prefix_(std::move(prefix)) {}

  template <class T>
  void operator()(const char* key, T& value, const Spec& spec) {
    const std::string problem = spec_problem(value, spec);
    if (!problem.empty()) issues_.add(key_path(prefix_, key), value_text(value), problem);
  }

  template <class S>
  void section(const char* key, S& sub, const char* /*doc*/) {
    SpecChecker nested(issues_, key_path(prefix_, key));
    sub.visit(nested);
    sub.check(issues_, key_path(prefix_, key));
  }
  // An optional section is checked only when it is present.
  template <class S>
  void section(const char* key, std::optional<S>& sub, const char* doc) {
    if (sub) section(key, *sub, doc);
  }

 private:
  Issues& issues_;
  std::string prefix_;
};

// Spec checks plus the struct's own cross-field check().
template <class Options>
void validate(const Options& options, Issues& issues, const std::string& prefix) {
  Options copy = options;
  SpecChecker checker(issues, prefix);
  copy.visit(checker);
  options.check(issues, prefix);
}

}  // namespace sp
