#include "io/yaml_options.h"

#include <cmath>
#include <cstdlib>

#include "core/error.h"

namespace sp {

YamlOptionsReader::YamlOptionsReader(const YAML::Node& node, std::string prefix, std::filesystem::path base_dir,
                                     Issues& issues)
    : node_(node), prefix_(std::move(prefix)), base_dir_(std::move(base_dir)), issues_(issues) {}

int YamlOptionsReader::line_of(const YAML::Node& node) {
  const int line = node.Mark().line;
  return line >= 0 ? line + 1 : 0;
}

std::string YamlOptionsReader::scalar_text(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  if (node.IsSequence()) return "[list]";
  if (node.IsMap()) return "{mapping}";
  return "";
}

void YamlOptionsReader::wrong_type(const YAML::Node& node, const char* key, const std::string& expected) {
  issues_.add(key_path(prefix_, key), scalar_text(node), expected, line_of(node));
}

bool YamlOptionsReader::parse(const YAML::Node& node, const char* key, bool& out) {
  if (node.IsScalar()) {
    const std::string& text = node.Scalar();
    if (text == "true" || text == "false") {
      out = text == "true";
      return true;
    }
  }
  wrong_type(node, key, "true or false");
  return false;
}

bool YamlOptionsReader::parse(const YAML::Node& node, const char* key, int& out) {
  if (node.IsScalar()) {
    const std::string& text = node.Scalar();
    char* end = nullptr;
    const long value = std::strtol(text.c_str(), &end, 10);
    if (!text.empty() && end && *end == '\0' && value >= INT32_MIN && value <= INT32_MAX) {
      out = static_cast<int>(value);
      return true;
    }
  }
  wrong_type(node, key, "an integer");
  return false;
}

bool YamlOptionsReader::parse(const YAML::Node& node, const char* key, double& out) {
  if (node.IsScalar()) {
    const std::string& text = node.Scalar();
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (!text.empty() && end && *end == '\0' && std::isfinite(value)) {
      out = value;
      return true;
    }
  }
  wrong_type(node, key, "a finite number");
  return false;
}

bool YamlOptionsReader::parse(const YAML::Node& node, const char* key, std::string& out) {
  if (node.IsScalar()) {
    out = node.Scalar();
    return true;
  }
  wrong_type(node, key, "a string");
  return false;
}

namespace {

// `..` after a symbolic link means the link target's parent, as when the file is opened: a
// camera.yaml in a symlinked dataset folder names paths relative to where the folder really is.
// Lexical normalisation would drop the link and its `..` together, so symlinks are resolved first
// (the existing part of the path; the rest, which may not exist yet, is normalised lexically).
std::filesystem::path resolved(const std::filesystem::path& path) {
  std::error_code error;
  std::filesystem::path out = std::filesystem::weakly_canonical(path, error);
  return error ? path : out;
}

}  // namespace

bool YamlOptionsReader::parse(const YAML::Node& node, const char* key, ConfigPath& out) {
  std::string text;
  if (!parse(node, key, text)) return false;
  const std::filesystem::path path(text);
  // A path in the file is relative to the file; one given on the command line (--set) is relative
  // to the working directory, as in every command-line tool.
  const std::string& tag = node.Tag();
  const std::string command_line = kCommandLineTag;
  std::filesystem::path base = base_dir_;
  if (tag.compare(0, command_line.size(), command_line) == 0) {
    base = tag.size() > command_line.size() + 1 ? std::filesystem::path(tag.substr(command_line.size() + 1))
                                                : std::filesystem::current_path();
  }
  out.value = text.empty() || path.is_absolute() ? path : resolved(base / path);
  return true;
}

bool YamlOptionsReader::parse(const YAML::Node& node, const char* key, std::vector<double>& out) {
  if (!node.IsSequence()) {
    wrong_type(node, key, "a list of numbers");
    return false;
  }
  std::vector<double> values;
  for (std::size_t i = 0; i < node.size(); ++i) {
    double value = 0.0;
    const std::string item_key = std::string(key) + "[" + std::to_string(i) + "]";
    if (!parse(node[i], item_key.c_str(), value)) return false;
    values.push_back(value);
  }
  out = std::move(values);
  return true;
}

bool YamlOptionsReader::parse(const YAML::Node& node, const char* key, std::vector<std::string>& out) {
  if (!node.IsSequence()) {
    wrong_type(node, key, "a list of strings");
    return false;
  }
  std::vector<std::string> values;
  for (std::size_t i = 0; i < node.size(); ++i) {
    std::string value;
    const std::string item_key = std::string(key) + "[" + std::to_string(i) + "]";
    if (!parse(node[i], item_key.c_str(), value)) return false;
    values.push_back(value);
  }
  out = std::move(values);
  return true;
}

void YamlOptionsReader::finish() {
  if (!node_.IsMap()) return;
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    bool found = false;
    for (const std::string& candidate : known_) found = found || candidate == key;
    if (found) continue;
    const std::string suggestion = closest_match(key, known_);
    std::string expected = "unknown key";
    if (!suggestion.empty()) expected += " (did you mean '" + suggestion + "'?)";
    expected += "; valid keys here: " + join(known_);
    issues_.add_message(key_path(prefix_, key), expected, line_of(entry.first));
  }
}

std::string YamlOptionsWriter::format(double value) {
  // The shortest representation that reads back to the same double.
  for (int precision = 6; precision <= 17; ++precision) {
    std::ostringstream out;
    out.precision(precision);
    out << value;
    if (std::strtod(out.str().c_str(), nullptr) == value) {
      std::string text = out.str();
      const bool looks_integral = text.find_first_of(".eEn") == std::string::npos;
      return looks_integral ? text + ".0" : text;
    }
  }
  return std::to_string(value);
}

std::string YamlOptionsWriter::format(const std::string& value) {
  std::string out = "\"";
  for (char c : value) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string YamlOptionsWriter::format(const std::vector<double>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + format(values[i]);
  return out + "]";
}

std::string YamlOptionsWriter::format(const std::vector<std::string>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + values[i];
  return out + "]";
}

void apply_overrides(YAML::Node& root, const std::vector<std::string>& overrides, const std::filesystem::path& base) {
  for (const std::string& override_text : overrides) {
    const std::size_t equals = override_text.find('=');
    if (equals == std::string::npos || equals == 0) {
      throw ConfigError("--set '" + override_text + "': expected KEY=VALUE, e.g. dynamic.enabled=true");
    }
    const std::string key = override_text.substr(0, equals);
    YAML::Node value;
    try {
      value = YAML::Load(override_text.substr(equals + 1));
    } catch (const YAML::Exception& e) {
      throw ConfigError("--set '" + override_text + "': the value is not valid YAML: " + e.msg);
    }
    std::vector<std::string> parts;
    for (std::size_t start = 0; start <= key.size();) {
      const std::size_t dot = std::min(key.find('.', start), key.size());
      parts.push_back(key.substr(start, dot - start));
      start = dot + 1;
    }
    if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);
    // yaml-cpp nodes are handles: walking with a copy and assigning through it edits the document.
    std::vector<YAML::Node> chain{root};
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
      YAML::Node next = chain.back()[parts[i]];
      if (!next.IsDefined() || next.IsNull()) {
        chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
        next = chain.back()[parts[i]];
      } else if (!next.IsMap()) {
        throw ConfigError("--set '" + override_text + "': '" + parts[i] + "' is a value, not a section");
      }
      chain.push_back(next);
    }
    value.SetTag(base.empty() ? std::string(kCommandLineTag)
                              : std::string(kCommandLineTag) + "|" + std::filesystem::absolute(base).string());
    chain.back()[parts.back()] = value;
  }
}

YAML::Node load_yaml_file(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw ConfigError(path.string() + ": no such file (expected a YAML configuration file)");
  }
  try {
    return YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw ConfigError(path.string() + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
}

}  // namespace sp
