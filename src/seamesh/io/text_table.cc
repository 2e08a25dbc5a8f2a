#include "seamesh/io/text_table.h"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "seamesh/core/error.h"

namespace seamesh {

std::vector<TextRow> read_text_rows(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw IoError(fmt::format("cannot open '{}'", path));
  std::vector<TextRow> rows;
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    TextRow row;
    row.line_number = n;
    std::string cur;
    for (char c : line.substr(first)) {
      if (c == ' ' || c == '\t' || c == ',') {
        if (!cur.empty()) row.fields.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (!cur.empty()) row.fields.push_back(cur);
    rows.push_back(std::move(row));
  }
  if (f.bad()) throw IoError(fmt::format("error while reading '{}'", path));
  return rows;
}

double parse_double_field(const std::string& field, const std::string& path, int line) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(field.c_str(), &end);
  if (end == field.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw IoError(fmt::format("{}:{}: '{}' is not a finite number", path, line, field));
  return v;
}

}  // namespace seamesh
