#include "seamesh/core/settings.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/core/provenance.h"

namespace seamesh {
std::string Settings::format_number(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 1e15) return fmt::format("{}", (long long)v);
  return fmt::format("{:.10g}", v);
}

namespace {

// A control character other than tab, newline and carriage return cannot be
// written so that FileStorage reads it back: its \x and octal escapes
// swallow the character after them.
bool has_unwritable_char(const std::string& s) {
  for (unsigned char c : s)
    if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') return true;
  return false;
}

}  // namespace

std::string Settings::quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      default: out += c;
    }
  }
  return out + "\"";
}

Settings Settings::load(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw SettingsError(fmt::format("settings file '{}' is a folder, not a settings file", path));
  std::ifstream probe(path);
  if (!probe) throw SettingsError(fmt::format("settings file '{}' cannot be opened", path));
  std::stringstream ss;
  ss << probe.rdbuf();
  return from_string(ss.str(), path);
}

namespace {

// OpenCV's YAML parser (4.6) can loop forever on malformed text (fuzz_settings
// found " a: 1\ne:--\nd: ]\n"), so the text is first checked against the
// subset settings files use: `KEY: VALUE` lines, comments, blocks under a
// `KEY:` or `KEY: !!opencv-matrix` line, and flow lists `[...]` that may span
// lines. Throws SettingsError naming the file and line.
void check_settings_text(const std::string& text, const std::string& name) {
  const size_t nul = text.find('\0');
  if (nul != std::string::npos)
    throw SettingsError(fmt::format("settings file '{}' is not a text file (byte {} is NUL)", name, nul));
  int depth = 0;        // open [ / { of a flow list, across lines
  int open_indent = -1;  // indent of the innermost `KEY:` line that opens a block; -1: none
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    auto fail = [&](const std::string& why) {
      throw SettingsError(fmt::format("settings file '{}' line {}: {}", name, n, why));
    };
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // The line without its comment, and its brackets, outside quotes.
    std::string body;
    char quote = 0;
    bool escaped = false;
    const int depth_before = depth;
    for (char c : line) {
      if (quote) {
        if (escaped) escaped = false;
        else if (quote == '"' && c == '\\') escaped = true;
        else if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#' && (body.empty() || body.back() == ' ' || body.back() == '\t')) {
        break;
      } else if (c == '[' || c == '{') {
        ++depth;
      } else if (c == ']' || c == '}') {
        if (--depth < 0) fail(fmt::format("'{}' closes nothing", c));
      }
      body += c;
    }
    if (quote) fail("a quoted string is not closed on its line");
    if (depth_before > 0) continue;  // inside a flow list: any values
    while (!body.empty() && (body.back() == ' ' || body.back() == '\t')) body.pop_back();
    if (body.empty()) continue;
    if (body[0] == '%') {
      if (n == 1 && body.rfind("%YAML", 0) == 0) continue;
      fail("a directive is only allowed on the first line (%YAML:1.0)");
    }
    if (body == "---" || body == "...") continue;
    const size_t indent = body.find_first_not_of(' ');
    if (body[indent] == '\t' || body.find('\t') < indent) fail("indented with a tab");
    const size_t colon = body.find(':', indent);
    // ORB-SLAM2's own files have `Viewer.PointSize:2`: no space is needed.
    const bool key_ok = colon != std::string::npos && colon > indent &&
                        body.find_first_of(" []{},\"'", indent) >= colon;
    if (!key_ok) fail("expected KEY: VALUE");
    if (indent > 0 && (open_indent < 0 || (int)indent <= open_indent))
      fail("indented, but no line above opens a block (KEY: alone, or KEY: !!opencv-matrix)");
    if (indent == 0) open_indent = -1;
    const std::string value = colon + 1 < body.size() ? body.substr(body.find_first_not_of(' ', colon + 1)) : "";
    if (value.empty() || value.rfind("!!", 0) == 0) open_indent = (int)indent;
  }
  if (depth > 0) throw SettingsError(fmt::format("settings file '{}': a '[' or '{{' is never closed", name));
}

}  // namespace

Settings Settings::from_string(const std::string& text_in, const std::string& name) {
  Settings s;
  s.source_ = name;
  check_settings_text(text_in, name);
  std::string text = text_in;
  // FileStorage needs the YAML directive to pick its YAML parser from memory.
  if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n" + text;
  cv::FileStorage fs;
  try {
    if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML))
      throw SettingsError(fmt::format("settings file '{}' does not parse as YAML", name));
  } catch (const cv::Exception& e) {
    throw SettingsError(fmt::format("settings file '{}' does not parse as YAML: {}", name, e.msg));
  }
  const cv::FileNode root = fs.root();
  if (root.isNone() || root.empty())
    throw SettingsError(fmt::format("settings file '{}' holds no settings (it is empty or only comments); expected "
                                    "'key: value' lines such as 'Camera.fx: 517.3'",
                                    name));
  if (!root.isMap())
    throw SettingsError(
        fmt::format("settings file '{}' is not a map of 'key: value' lines (its top level is a list or a value)", name));
  s.flatten(root, "");
  return s;
}

// Nested maps become dotted keys, in file order. FileStorage resolves a key
// given twice to its first value; a dotted key and its nested spelling
// (`Mapping.lp_px` and `Mapping: {lp_px}`) are one key too, and the first in
// the file wins the same way. Either way the user meant one of them, so say so.
void Settings::flatten(const cv::FileNode& map, const std::string& prefix) {
  std::set<std::string> here;
  for (const auto& k : map.keys()) {
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (!here.insert(k).second || values_.count(key)) {
      spdlog::warn("settings '{}': key '{}' is given more than once; the first value is used", source_, key);
      continue;
    }
    const cv::FileNode node = map[k];
    Value mv;
    if (node.isMap() && read_matrix(node, &mv)) {
      values_[key] = mv;
      continue;
    }
    if (node.isMap()) {
      flatten(node, key);
      continue;
    }
    Value v;
    if (node.isInt()) {
      v.type = Value::kInt;
      v.num = (double)(int)node;
    } else if (node.isReal()) {
      v.type = Value::kReal;
      v.num = (double)node;
    } else if (node.isString()) {
      v.type = Value::kString;
      v.str = (std::string)node;
    } else {
      v.type = Value::kOther;  // sequences, matrices: readable only by stages that know them
    }
    values_[key] = v;
  }
}

bool Settings::read_matrix(const cv::FileNode& node, Value* v) {
  const cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
  if (!rows.isInt() || !cols.isInt() || !data.isSeq()) return false;
  v->type = Value::kMatrix;
  v->rows = (int)rows;
  v->cols = (int)cols;
  v->data.clear();
  for (const auto& e : data) {
    if (!e.isInt() && !e.isReal()) return false;
    v->data.push_back((double)e);
  }
  return true;
}

std::vector<double> Settings::get_matrix(const std::string& key, int rows, int cols) const {
  const Value* v = find(key);
  if (!v) fail(key, "is required but missing");
  if (v->type != Value::kMatrix) fail(key, "must be a matrix (!!opencv-matrix with rows, cols and data)");
  if (v->rows <= 0 || v->cols <= 0 || (size_t)v->rows * (size_t)v->cols != v->data.size())
    fail(key, fmt::format("is a {}x{} matrix but holds {} values", v->rows, v->cols, v->data.size()));
  if ((rows > 0 && v->rows != rows) || (cols > 0 && v->cols != cols))
    fail(key, fmt::format("must be a {}x{} matrix, got {}x{}", rows > 0 ? std::to_string(rows) : "n",
                          cols > 0 ? std::to_string(cols) : "n", v->rows, v->cols));
  for (double d : v->data)
    if (!std::isfinite(d)) fail(key, "must hold finite values");
  std::string repr = fmt::format("{{ rows: {}, cols: {}, dt: d, data: [", v->rows, v->cols);
  for (size_t i = 0; i < v->data.size(); ++i) repr += (i ? ", " : "") + format_number(v->data[i]);
  record(key, repr + "] }");
  return v->data;
}

std::optional<std::string> Settings::first_present(const std::vector<std::string>& keys) const {
  for (const auto& k : keys)
    if (has(k)) return k;
  return std::nullopt;
}

const Settings::Value* Settings::find(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end()) return nullptr;
  used_.insert(key);
  return &it->second;
}

void Settings::fail(const std::string& key, const std::string& what) const {
  throw SettingsError(fmt::format("settings '{}': key '{}' {}", source_, key, what));
}

double Settings::get_double(const std::string& key, double min, double max) const {
  const Value* v = find(key);
  if (!v) fail(key, "is required but missing");
  if (v->type == Value::kString) {
    // Accept numbers written as strings ("1e-3"); FileStorage reads some that way.
    try {
      size_t pos = 0;
      double d = std::stod(v->str, &pos);
      if (pos != v->str.size()) throw std::invalid_argument("trailing");
      const_cast<Value*>(v)->num = d;
    } catch (const std::exception&) {
      fail(key, fmt::format("must be a number, got '{}'", v->str));
    }
  } else if (v->type != Value::kInt && v->type != Value::kReal) {
    fail(key, "must be a number");
  }
  if (!std::isfinite(v->num)) fail(key, "must be finite");
  if (v->num < min || v->num > max)
    fail(key, fmt::format("is {} but must be in [{}, {}]", format_number(v->num), format_number(min),
                          format_number(max)));
  record(key, format_number(v->num));
  return v->num;
}

int Settings::get_int(const std::string& key, int min, int max) const {
  const Value* v = find(key);
  if (!v) fail(key, "is required but missing");
  if (v->type == Value::kReal && v->num != std::floor(v->num))
    fail(key, fmt::format("must be an integer, got {}", format_number(v->num)));
  if (v->type != Value::kInt && v->type != Value::kReal) fail(key, "must be an integer");
  if (v->num < min || v->num > max)
    fail(key, fmt::format("is {} but must be in [{}, {}]", format_number(v->num), min, max));
  record(key, format_number(v->num));
  return (int)v->num;
}

std::string Settings::get_string(const std::string& key) const {
  const Value* v = find(key);
  if (!v) fail(key, "is required but missing");
  std::string out;
  if (v->type == Value::kString) {
    out = v->str;
  } else if (v->type == Value::kInt || v->type == Value::kReal) {
    // A name that looks like a number (a Jerlov water type "5"): the text as
    // written on the command line, else the number's shortest form.
    out = v->str.empty() ? format_number(v->num) : v->str;
  } else {
    fail(key, "must be a string");
  }
  if (has_unwritable_char(out)) fail(key, "holds a control character");
  record(key, quote(out));
  return out;
}

double Settings::get_double_or(const std::string& key, double def, double min, double max) const {
  if (has(key)) return get_double(key, min, max);
  SEAMESH_CHECK(def >= min && def <= max, "default of " + key + " out of its own range");
  record(key, format_number(def));
  return def;
}

int Settings::get_int_or(const std::string& key, int def, int min, int max) const {
  if (has(key)) return get_int(key, min, max);
  SEAMESH_CHECK(def >= min && def <= max, "default of " + key + " out of its own range");
  record(key, format_number(def));
  return def;
}

bool Settings::get_bool_or(const std::string& key, bool def) const {
  const Value* v = find(key);
  if (!v) {
    record(key, def ? "1" : "0");
    return def;
  }
  bool out = false;
  if (v->type == Value::kInt && (v->num == 0 || v->num == 1)) {
    out = v->num == 1;
  } else if (v->type == Value::kString && (v->str == "true" || v->str == "false")) {
    out = v->str == "true";
  } else {
    fail(key, "must be a boolean (0/1 or true/false)");
  }
  record(key, out ? "1" : "0");
  return out;
}

std::string Settings::get_string_or(const std::string& key, const std::string& def) const {
  if (has(key)) return get_string(key);
  record(key, quote(def));
  return def;
}

std::string Settings::get_choice_or(const std::string& key, const std::string& def,
                                    const std::vector<std::string>& choices) const {
  const std::string v = get_string_or(key, def);
  for (const auto& c : choices)
    if (c == v) return v;
  std::string all;
  for (const auto& c : choices) all += (all.empty() ? "" : ", ") + c;
  fail(key, fmt::format("is '{}' but must be one of: {}", v, all));
}

void Settings::set(const std::string& key, const std::string& value) {
  Value v;
  try {
    size_t pos = 0;
    double d = std::stod(value, &pos);
    if (pos == value.size()) {
      v.type = (d == std::floor(d) && value.find_first_of(".eE") == std::string::npos) ? Value::kInt
                                                                                          : Value::kReal;
      v.num = d;
      v.str = value;
      values_[key] = v;
      return;
    }
  } catch (const std::exception&) {
  }
  v.type = Value::kString;
  v.str = value;
  values_[key] = v;
}

void Settings::set(const std::string& key, double value) {
  Value v;
  v.type = Value::kReal;
  v.num = value;
  values_[key] = v;
}

void Settings::record(const std::string& key, const std::string& value_repr) const {
  effective_[key] = value_repr;
}

void Settings::warn_deprecated(const std::string& old_key, const std::string& key) const {
  if (warned_.insert(old_key).second)
    spdlog::warn("settings '{}': key '{}' is deprecated; use '{}'", source_, old_key, key);
}

void Settings::move_effective(const std::string& from, const std::string& to) const {
  auto it = effective_.find(from);
  if (it == effective_.end()) return;
  effective_[to] = it->second;
  effective_.erase(from);
}

std::vector<std::string> Settings::unused_keys() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : values_)
    if (!used_.count(k)) out.push_back(k);
  return out;
}

std::string Settings::effective_yaml() const {
  std::string out = "%YAML:1.0\n---\n# Effective seamesh settings (values read or defaulted), written by " +
                    generator_name() + ".\n";
  std::string source = source_;
  for (char& c : source)
    if (c == '\n' || c == '\r') c = ' ';  // a comment ends at the line's end
  out += fmt::format("# Source: {}\n", source);
  for (const auto& [k, v] : effective_) out += fmt::format("{}: {}\n", k, v);
  return out;
}

void Settings::write_effective(const std::string& path) const { write_file_atomic(path, effective_yaml()); }

}  // namespace seamesh
