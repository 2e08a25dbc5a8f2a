#include "seamesh/core/option_table.h"

#include <cmath>

namespace seamesh {

bool OptionRange::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string OptionRange::text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  const auto n = [](double v) { return Settings::format_number(v); };
  if (!has_lo && !has_hi) return "any";
  if (!has_hi) return fmt::format("{} {}", lo_open ? "above" : "at least", n(lo));
  if (!has_lo) return fmt::format("{} {}", hi_open ? "below" : "at most", n(hi));
  return fmt::format("in {}{}, {}{}", lo_open ? "(" : "[", n(lo), n(hi), hi_open ? ")" : "]");
}

std::string option_yaml_value(double v) { return Settings::format_number(v); }
std::string option_yaml_value(int v) { return std::to_string(v); }
std::string option_yaml_value(uint64_t v) { return std::to_string(v); }
std::string option_yaml_value(bool v) { return v ? "true" : "false"; }
std::string option_yaml_value(const std::string& v) { return Settings::quote(v); }

namespace {

// `text` as comment lines of at most `width` characters after "# ".
std::string comment(const std::string& text, size_t width = 98) {
  std::string out, line;
  size_t i = 0;
  while (i < text.size()) {
    size_t j = text.find(' ', i);
    if (j == std::string::npos) j = text.size();
    const std::string word = text.substr(i, j - i);
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      out += "# " + line + "\n";
      line.clear();
    }
    if (!word.empty()) line += (line.empty() ? "" : " ") + word;
    i = j + 1;
  }
  if (!line.empty()) out += "# " + line + "\n";
  return out;
}

std::string deprecation(const OptionDoc& o) {
  if (o.deprecated_keys.empty()) return "";
  std::string keys;
  for (const auto& k : o.deprecated_keys) keys += (keys.empty() ? "`" : ", `") + k + "`";
  return fmt::format(" Formerly {} (still read, with a warning).", keys);
}

std::string markdown_cell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

}  // namespace

std::string options_yaml(const std::vector<OptionSection>& sections) {
  std::string out =
      "%YAML:1.0\n---\n"
      "# Every seamesh setting at its default, as `seamesh settings` prints it.\n"
      "# Required keys are commented out: give them for your camera.\n";
  for (const auto& sec : sections) {
    out += fmt::format("\n# ===== {} =====\n", sec.title);
    if (!sec.intro.empty()) out += comment(sec.intro);
    for (const auto& o : sec.options) {
      out += "\n" + comment(o.doc + deprecation(o));
      out += comment(fmt::format("Unit: {}. Allowed: {}.", o.unit, o.range));
      if (o.required())
        out += fmt::format("# {}: (required)\n", o.key);
      else
        out += fmt::format("{}: {}\n", o.key, o.default_yaml);
    }
  }
  return out;
}

std::string options_markdown(const std::vector<OptionSection>& sections) {
  std::string out;
  for (const auto& sec : sections) {
    out += fmt::format("### {}\n\n", sec.title);
    if (!sec.intro.empty()) out += sec.intro + "\n\n";
    out += "| key | default | unit | allowed | meaning |\n|---|---|---|---|---|\n";
    for (const auto& o : sec.options) {
      const std::string def = o.required() ? "required" : "`" + o.default_yaml + "`";
      out += fmt::format("| `{}` | {} | {} | {} | {} |\n", o.key, markdown_cell(def), markdown_cell(o.unit),
                         markdown_cell(o.range), markdown_cell(o.doc + deprecation(o)));
    }
    out += "\n";
  }
  return out;
}

}  // namespace seamesh
