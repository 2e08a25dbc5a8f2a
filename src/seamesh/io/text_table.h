#pragma once
// Line-oriented parsing shared by the trajectory and dataset list readers.
#include <string>
#include <vector>

namespace seamesh {

// One non-empty, non-comment line of a whitespace- or comma-separated text file.
struct TextRow {
  int line_number = 0;              // 1-based, for messages
  std::vector<std::string> fields;
};

// Reads `path`, skipping blank lines and lines starting with '#'. Fields are
// split on whitespace and commas. Throws IoError when the file cannot be read.
std::vector<TextRow> read_text_rows(const std::string& path);

// Parses a field as a finite double; throws IoError "file:line: ..." otherwise.
double parse_double_field(const std::string& field, const std::string& path, int line);

}  // namespace seamesh
