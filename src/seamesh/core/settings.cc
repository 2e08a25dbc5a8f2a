#include "seamesh/core/settings.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"

namespace seamesh {
namespace {

std::string format_number(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 1e15) return fmt::format("{}", (long long)v);
  return fmt::format("{:.10g}", v);
}

}  // namespace

Settings Settings::load(const std::string& path) {
  std::ifstream probe(path);
  if (!probe) throw SettingsError(fmt::format("settings file '{}' cannot be opened", path));
  std::stringstream ss;
  ss << probe.rdbuf();
  return from_string(ss.str(), path);
}

Settings Settings::from_string(const std::string& text_in, const std::string& name) {
  Settings s;
  s.source_ = name;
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
  // Flatten nested maps into dotted keys.
  std::vector<std::pair<std::string, cv::FileNode>> stack;
  cv::FileNode root = fs.root();
  for (const auto& k : root.keys()) stack.emplace_back(k, root[k]);
  while (!stack.empty()) {
    auto [key, node] = stack.back();
    stack.pop_back();
    Value v;
    if (node.isMap()) {
      for (const auto& k : node.keys()) stack.emplace_back(key + "." + k, node[k]);
      continue;
    } else if (node.isInt()) {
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
    s.values_[key] = v;
  }
  return s;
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
  record(key, "\"" + out + "\"");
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
  record(key, "\"" + def + "\"");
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

std::vector<std::string> Settings::unused_keys() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : values_)
    if (!used_.count(k)) out.push_back(k);
  return out;
}

std::string Settings::effective_yaml() const {
  std::string out = "%YAML:1.0\n---\n# Effective seamesh settings (values read or defaulted).\n";
  out += fmt::format("# Source: {}\n", source_);
  for (const auto& [k, v] : effective_) out += fmt::format("{}: {}\n", k, v);
  return out;
}

void Settings::write_effective(const std::string& path) const { write_file_atomic(path, effective_yaml()); }

}  // namespace seamesh
