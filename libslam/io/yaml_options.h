#pragma once
// Reads and writes options structs (see core/options.h) as YAML.
//
// YamlOptionsReader fills a struct from a YAML mapping and records every problem in an Issues list
// instead of stopping at the first: missing required keys, values of the wrong type, enum strings
// that are not a valid choice, values outside their Spec, and keys the struct does not have (with
// a "did you mean" when one is close). Relative ConfigPath values are resolved against base_dir,
// or against the working directory for values given on the command line (kCommandLineTag).
//
// YamlOptionsWriter prints a struct as commented YAML (`--print-config`, run records).
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "core/options.h"
#include "core/strings.h"

namespace sp {

// The tag apply_overrides() puts on values from the command line, so that relative paths among
// them resolve against the working directory instead of the config file's folder.
inline constexpr const char* kCommandLineTag = "!stillpoint-command-line";

class YamlOptionsReader {
 public:
  YamlOptionsReader(const YAML::Node& node, std::string prefix, std::filesystem::path base_dir, Issues& issues);

  template <class T>
  void operator()(const char* key, T& value, const Spec& spec) {
    known_.emplace_back(key);
    const YAML::Node child = lookup(key);
    if (!child) {
      if (spec.is_required()) {
        issues_.add_message(key_path(prefix_, key), std::string("missing (") + spec.doc() + ")", line_of(node_));
      }
      return;
    }
    T parsed = value;
    if (!parse(child, key, parsed)) return;
    const std::string problem = spec_problem(parsed, spec);
    if (!problem.empty()) {
      issues_.add(key_path(prefix_, key), scalar_text(child), problem, line_of(child));
      return;
    }
    value = std::move(parsed);
  }

  template <class S>
  void section(const char* key, S& sub, const char* /*doc*/) {
    known_.emplace_back(key);
    const YAML::Node child = lookup(key);
    if (!child) {
      read_section(YAML::Node(YAML::NodeType::Map), key, sub);
      return;
    }
    if (!child.IsMap()) {
      issues_.add(key_path(prefix_, key), scalar_text(child), "a mapping of keys (a section)", line_of(child));
      return;
    }
    read_section(child, key, sub);
  }

  template <class S>
  void section(const char* key, std::optional<S>& sub, const char* doc) {
    if (!lookup(key)) {
      known_.emplace_back(key);
      return;
    }
    if (!sub) sub.emplace();
    section(key, *sub, doc);
  }

  // Reports keys of this mapping that no visited field claimed.
  void finish();

 private:
  template <class S>
  void read_section(const YAML::Node& child, const char* key, S& sub) {
    YamlOptionsReader nested(child, key_path(prefix_, key), base_dir_, issues_);
    sub.visit(nested);
    nested.finish();
    sub.check(issues_, key_path(prefix_, key));
  }

  bool parse(const YAML::Node& node, const char* key, bool& out);
  bool parse(const YAML::Node& node, const char* key, int& out);
  bool parse(const YAML::Node& node, const char* key, double& out);
  bool parse(const YAML::Node& node, const char* key, std::string& out);
  bool parse(const YAML::Node& node, const char* key, ConfigPath& out);
  bool parse(const YAML::Node& node, const char* key, std::vector<double>& out);
  bool parse(const YAML::Node& node, const char* key, std::vector<std::string>& out);
  template <class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
  bool parse(const YAML::Node& node, const char* key, E& out) {
    std::string text;
    if (!parse(node, key, text)) return false;
    if (const auto parsed = enum_from_string<E>(text)) {
      out = *parsed;
      return true;
    }
    issues_.add(key_path(prefix_, key), text, "one of: " + join(enum_spellings<E>()), line_of(node));
    return false;
  }

  // Const lookup: never inserts the key into the document.
  YAML::Node lookup(const char* key) const {
    const YAML::Node& node = node_;
    return node[key];
  }
  void wrong_type(const YAML::Node& node, const char* key, const std::string& expected);
  static int line_of(const YAML::Node& node);
  static std::string scalar_text(const YAML::Node& node);

  YAML::Node node_;
  std::string prefix_;
  std::filesystem::path base_dir_;
  Issues& issues_;
  std::vector<std::string> known_;
};

// Prints options as YAML, one key per line, each with its doc as a comment.
class YamlOptionsWriter {
 public:
  explicit YamlOptionsWriter(int indent = 0) : indent_(indent) {}

  template <class T>
  void operator()(const char* key, T& value, const Spec& spec) {
    line(key, format(value), spec.doc());
  }

  template <class S>
  void section(const char* key, S& sub, const char* doc) {
    out_ << pad() << key << ":" << comment(doc) << "\n";
    YamlOptionsWriter nested(indent_ + 2);
    sub.visit(nested);
    out_ << nested.str();
  }

  template <class S>
  void section(const char* key, std::optional<S>& sub, const char* doc) {
    if (sub) section(key, *sub, doc);
  }

  std::string str() const { return out_.str(); }

  static std::string format(bool value) { return value ? "true" : "false"; }
  static std::string format(int value) { return std::to_string(value); }
  static std::string format(double value);
  static std::string format(const std::string& value);
  static std::string format(const ConfigPath& value) { return format(value.value.string()); }
  static std::string format(const std::vector<double>& values);
  static std::string format(const std::vector<std::string>& values);
  template <class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
  static std::string format(E value) {
    return enum_to_string(value);
  }

 private:
  void line(const char* key, const std::string& value, const char* doc) {
    out_ << pad() << key << ": " << value << comment(doc) << "\n";
  }
  std::string pad() const { return std::string(static_cast<std::size_t>(indent_), ' '); }
  static std::string comment(const char* doc) { return doc && *doc ? std::string("  # ") + doc : std::string(); }

  int indent_;
  std::ostringstream out_;
};

// Reads a YAML file into a node; throws ConfigError naming the file (and line for syntax errors).
YAML::Node load_yaml_file(const std::filesystem::path& path);

// Applies "section.key=value" overrides to a loaded document (the value is parsed as YAML, so
// `dynamic.classes=[person, chair]` and `dynamic.enabled=true` work). Throws ConfigError for an
// override without '=' or whose path runs through a value that is not a section. Relative paths
// among the values resolve against `base`, or the working directory when it is empty.
void apply_overrides(YAML::Node& root, const std::vector<std::string>& overrides,
                     const std::filesystem::path& base = {});

// Reads a whole options struct from a YAML file, with optional overrides (see apply_overrides).
// All problems are collected and thrown together as one ConfigError that names the file.
template <class Options>
Options read_options_file(const std::filesystem::path& path, const std::vector<std::string>& overrides = {},
                          const std::filesystem::path& override_base = {}) {
  YAML::Node root = load_yaml_file(path);
  apply_overrides(root, overrides, override_base);
  Issues issues;
  Options options;
  if (!root.IsMap()) {
    issues.add("(top level)", "", "a YAML mapping of sections");
  } else {
    YamlOptionsReader reader(root, "", std::filesystem::absolute(path).parent_path(), issues);
    options.visit(reader);
    reader.finish();
    options.check(issues, "");
  }
  for (const std::string& override_text : overrides) {
    issues.set_origin(override_text.substr(0, override_text.find('=')), "--set " + override_text);
  }
  issues.throw_if_any(path.string());
  return options;
}

template <class Options>
std::string options_to_yaml(const Options& options) {
  Options copy = options;
  YamlOptionsWriter writer;
  copy.visit(writer);
  return writer.str();
}

}  // namespace sp
