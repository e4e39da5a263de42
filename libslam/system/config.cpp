#include "system/config.h"

#include "io/yaml_options.h"

namespace sp {

SlamConfig load_config(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  return read_options_file<SlamConfig>(path, overrides);
}

std::string config_to_yaml(const SlamConfig& config) { return options_to_yaml(config); }

}  // namespace sp
