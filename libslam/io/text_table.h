#pragma once
// Line-oriented text lists (TUM lists, EuRoC csv, trajectories): blank lines and '#' comments are
// skipped, fields are split on the separator (runs of spaces/tabs when it is ' ').
#include <filesystem>
#include <string>
#include <vector>

namespace sp {

struct TextRow {
  int line = 0;  // 1-based line number in the file
  std::vector<std::string> fields;
};

// Throws DatasetError when the file cannot be opened.
std::vector<TextRow> read_text_table(const std::filesystem::path& file, char separator);

}  // namespace sp
