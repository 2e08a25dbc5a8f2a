#pragma once
// The checked settings reader.
//
// seamesh reads ORB-SLAM2/3 settings files as they are (`%YAML:1.0`, flat
// dotted keys such as `Camera.fx`, `Viewer.PointSize:2`), through OpenCV's
// FileStorage, which parses them where yaml-cpp cannot. FileStorage returns 0
// for a missing key; this wrapper does not: every getter either has an
// explicit documented default or is required, and a missing required key, a
// value of the wrong type or a value out of range throws SettingsError naming
// the key and the file. Nested maps are flattened to dotted keys, so
// `Mapping: {lp_px: 40}` and `Mapping.lp_px: 40` are the same key.
//
// Every value read (given or defaulted) is recorded, so the effective
// settings can be printed at start-up and written beside the results. Keys in
// the file that no stage read are reported by unused_keys() (a warning, since
// ORB-SLAM files carry viewer keys we do not use).
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace cv {
class FileNode;
}

namespace seamesh {

class Settings {
 public:
  // No file: every getter returns its default, required getters throw.
  Settings() = default;
  // Throws SettingsError naming the file when it is missing, a folder, does
  // not parse, or holds no `key: value` map (empty, or only comments). A key
  // given twice is a warning; the first value is used.
  static Settings load(const std::string& path);
  // Parses settings text (for tests and for embedded defaults); `name` is
  // used in messages in place of a file name.
  static Settings from_string(const std::string& yaml, const std::string& name = "<string>");

  const std::string& source() const { return source_; }
  bool has(const std::string& key) const { return values_.count(key) > 0; }
  // The first of `keys` present in the file (for aliases such as Camera.fx /
  // Camera1.fx), or nullopt.
  std::optional<std::string> first_present(const std::vector<std::string>& keys) const;

  static constexpr double kInf = std::numeric_limits<double>::infinity();

  // Required values.
  double get_double(const std::string& key, double min = -kInf, double max = kInf) const;
  int get_int(const std::string& key, int min = std::numeric_limits<int>::min(),
              int max = std::numeric_limits<int>::max()) const;
  std::string get_string(const std::string& key) const;
  // Values with a default; the range applies to a given value and the default.
  double get_double_or(const std::string& key, double def, double min = -kInf, double max = kInf) const;
  int get_int_or(const std::string& key, int def, int min = std::numeric_limits<int>::min(),
                 int max = std::numeric_limits<int>::max()) const;
  bool get_bool_or(const std::string& key, bool def) const;
  std::string get_string_or(const std::string& key, const std::string& def) const;
  // A string that must be one of `choices`.
  std::string get_choice_or(const std::string& key, const std::string& def,
                            const std::vector<std::string>& choices) const;
  // A matrix (`KEY: !!opencv-matrix` with rows, cols and data, as ORB-SLAM2's
  // LEFT.K), row-major. `rows`/`cols` 0 = any. Throws SettingsError naming the
  // key when it is missing, not a matrix, of another shape or not finite.
  std::vector<double> get_matrix(const std::string& key, int rows, int cols) const;

  // Overrides (from the command line) take precedence over the file.
  void set(const std::string& key, const std::string& value);
  void set(const std::string& key, double value);

  // Records a value that a stage derived or chose itself, so it shows in the
  // effective settings (e.g. the camera picked from Camera1.* aliases).
  void record(const std::string& key, const std::string& value_repr) const;

  // A deprecated key was read in place of `key`: warns once per key.
  void warn_deprecated(const std::string& old_key, const std::string& key) const;
  // The value recorded under `from` is recorded under `to` instead (the
  // effective settings use a deprecated key's replacement).
  void move_effective(const std::string& from, const std::string& to) const;

  // A number as settings write it: integers without a decimal point, else
  // up to 10 significant digits.
  static std::string format_number(double v);

  // Keys present in the file that no getter asked for.
  std::vector<std::string> unused_keys() const;
  // `s` as a double-quoted YAML string that FileStorage reads back as `s`
  // (quotes, backslashes, tabs and newlines escaped). For record().
  static std::string quote(const std::string& s);
  // The effective settings, as a %YAML:1.0 file that load() reads back, every
  // value as it was read (get_string refuses a control character that could
  // not be written back).
  std::string effective_yaml() const;
  // Writes effective_yaml() atomically. Throws IoError.
  void write_effective(const std::string& path) const;

 private:
  struct Value {
    enum Type { kInt, kReal, kString, kMatrix, kOther } type = kOther;
    double num = 0;
    std::string str;
    int rows = 0, cols = 0;     // kMatrix
    std::vector<double> data;   // kMatrix, row-major
  };
  // `node` as a matrix when it is a map with rows, cols and a numeric data list.
  static bool read_matrix(const cv::FileNode& node, Value* v);
  const Value* find(const std::string& key) const;
  void flatten(const cv::FileNode& map, const std::string& prefix);
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  std::string source_ = "<defaults>";
  std::map<std::string, Value> values_;
  mutable std::set<std::string> used_;
  mutable std::map<std::string, std::string> effective_;
  mutable std::set<std::string> warned_;
};

}  // namespace seamesh
