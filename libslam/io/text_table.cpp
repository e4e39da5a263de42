#include "io/text_table.h"

#include <fstream>
#include <sstream>

#include "core/error.h"

namespace sp {

namespace {
std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}
}  // namespace

std::vector<TextRow> read_text_table(const std::filesystem::path& file, char separator) {
  std::ifstream in(file);
  if (!in) throw DatasetError(file.string() + ": cannot open file");
  std::vector<TextRow> rows;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    text = trim(text);
    if (text.empty() || text[0] == '#') continue;
    TextRow row{line, {}};
    if (separator == ' ') {
      std::istringstream fields(text);
      std::string field;
      while (fields >> field) row.fields.push_back(field);
    } else {
      std::istringstream fields(text);
      std::string field;
      while (std::getline(fields, field, separator)) row.fields.push_back(trim(field));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace sp
