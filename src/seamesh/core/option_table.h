#pragma once
// Declared settings: each option of a stage is declared once, in a table that
// gives its key, the field it sets, its range, unit and documentation. The
// default is the field's value in a default-constructed options struct.
//
// The reader (`read`), the range check (`check`), the effective settings
// (every value goes through Settings, which records it) and the reference of
// `seamesh settings` (`section`) all use the declaration, so the code, the
// checks and the documentation cannot drift apart.
//
//   static const OptionTable<Foo> table = [] {
//     OptionTable<Foo> t("Foo", "Read by `run`.");
//     t.real("Foo.gain", &Foo::gain, OptionRange::closed(0, 4), "-", "Gain of ...");
//     t.integer("Foo.ba_iterations", field(&Foo::ba, &Ba::iterations), ...);
//     return t;
//   }();
#include <fmt/format.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"

namespace seamesh {

// The allowed values of a number: an interval whose ends may be open.
struct OptionRange {
  double lo = -Settings::kInf, hi = Settings::kInf;
  bool lo_open = false, hi_open = false;

  static OptionRange any() { return {}; }
  static OptionRange closed(double lo, double hi) { return {lo, hi, false, false}; }
  static OptionRange left_open(double lo, double hi) { return {lo, hi, true, false}; }   // (lo, hi]
  static OptionRange right_open(double lo, double hi) { return {lo, hi, false, true}; }  // [lo, hi)
  static OptionRange open(double lo, double hi) { return {lo, hi, true, true}; }
  static OptionRange at_least(double lo) { return {lo, Settings::kInf, false, false}; }
  static OptionRange above(double lo) { return {lo, Settings::kInf, true, false}; }

  bool contains(double v) const;
  // "in [0, 1)", "at least 0", "above 0", "any"; integers without a decimal point.
  std::string text() const;
};

// One option as the documentation shows it.
struct OptionDoc {
  std::string key;
  std::string kind;          // "real", "int", "bool", "choice" or "string"
  std::string default_yaml;  // the default as a YAML value; empty when required
  std::string range;         // "in [0, 1)", "one of: a, b", "true or false"
  std::string unit;          // "m", "px", "frames"; "-" when it has none
  std::string doc;
  std::vector<std::string> deprecated_keys;
  bool required() const { return default_yaml.empty(); }
};

// The options of one stage, as `seamesh settings` prints them.
struct OptionSection {
  std::string title;  // "Mapping"
  std::string intro;  // which commands read them, and anything common to all
  std::vector<OptionDoc> options;
};

// The default's YAML spelling (a number's shortest form, a quoted string).
std::string option_yaml_value(double v);
std::string option_yaml_value(int v);
std::string option_yaml_value(uint64_t v);
std::string option_yaml_value(bool v);
std::string option_yaml_value(const std::string& v);

// A field of a nested struct, for a table entry: field(&T::a, &A::b) is o.a.b.
template <class... Members>
auto field(Members... path) {
  return [=](auto& o) -> decltype(auto) { return (o.*....*path); };
}

template <class T>
class OptionTable {
 public:
  struct Entry {
    OptionDoc doc;
    OptionRange range;
    std::vector<std::string> choices;
    bool is_required = false;
    // Reads the option from `key` into the struct (range checks included).
    std::function<void(const Settings&, const std::string& key, T&)> read;
    // What is wrong with the struct's value, or nullopt.
    std::function<std::optional<std::string>(T&)> problem;

    // An old key still read, with a warning, when `key` is absent.
    Entry& deprecated(std::string old_key) {
      doc.deprecated_keys.push_back(std::move(old_key));
      return *this;
    }
    // The documented rule, when check() enforces more than the range (an
    // odd number, a bound set by another option).
    Entry& rule(std::string text) {
      doc.range = std::move(text);
      return *this;
    }
    // No default: the key must be given.
    Entry& required() {
      is_required = true;
      doc.default_yaml.clear();
      return *this;
    }
  };

  OptionTable(std::string title, std::string intro) : title_(std::move(title)), intro_(std::move(intro)) {}

  template <class F>
  Entry& real(std::string key, F f, OptionRange r, std::string unit, std::string doc) {
    return number<double>(std::move(key), std::move(f), r, std::move(unit), std::move(doc), "real");
  }
  // An int or uint64_t field (read as an int: up to 2^31 - 1).
  template <class F>
  Entry& integer(std::string key, F f, OptionRange r, std::string unit, std::string doc) {
    using V = std::decay_t<decltype(std::invoke(f, std::declval<T&>()))>;
    static_assert(std::is_same_v<V, int> || std::is_same_v<V, uint64_t>, "an integer option is an int or uint64_t");
    return number<V>(std::move(key), std::move(f), r, std::move(unit), std::move(doc), "int");
  }
  template <class F>
  Entry& flag(std::string key, F f, std::string doc) {
    Entry& e = add(std::move(key), "bool", option_yaml_value(get(T{}, f)), "true or false", "bool", std::move(doc));
    e.read = [f](const Settings& s, const std::string& k, T& o) {
      auto& v = std::invoke(f, o);
      v = s.get_bool_or(k, v);
    };
    e.problem = [](T&) { return std::nullopt; };
    return e;
  }
  // A string that must be one of `choices`.
  template <class F>
  Entry& choice(std::string key, F f, std::vector<std::string> choices, std::string doc) {
    std::string all;
    for (const auto& c : choices) all += (all.empty() ? "" : ", ") + c;
    Entry& e = add(std::move(key), "choice", option_yaml_value(get(T{}, f)), "one of: " + all, "-", std::move(doc));
    e.choices = choices;
    e.read = [f, choices](const Settings& s, const std::string& k, T& o) {
      auto& v = std::invoke(f, o);
      v = s.get_choice_or(k, v, choices);
    };
    e.problem = [f, choices, all](T& o) -> std::optional<std::string> {
      const std::string& v = std::invoke(f, o);
      for (const auto& c : choices)
        if (c == v) return std::nullopt;
      return fmt::format("is '{}' but must be one of: {}", v, all);
    };
    return e;
  }
  // An enum spelled by name: `names` pairs each spelling with its value.
  template <class F, class E>
  Entry& enumeration(std::string key, F f, std::vector<std::pair<std::string, E>> names, std::string doc) {
    std::string all, def;
    for (const auto& [n, v] : names) {
      all += (all.empty() ? "" : ", ") + n;
      if (v == get(T{}, f)) def = n;
    }
    SEAMESH_CHECK(!def.empty(), "the default of " + key + " has no name");
    Entry& e = add(std::move(key), "choice", option_yaml_value(def), "one of: " + all, "-", std::move(doc));
    for (const auto& nv : names) e.choices.push_back(nv.first);
    e.read = [f, names](const Settings& s, const std::string& k, T& o) {
      auto& v = std::invoke(f, o);
      std::string cur, got;
      std::vector<std::string> spellings;
      for (const auto& [n, x] : names) {
        spellings.push_back(n);
        if (x == v) cur = n;
      }
      got = s.get_choice_or(k, cur, spellings);
      for (const auto& [n, x] : names)
        if (n == got) v = x;
    };
    e.problem = [](T&) { return std::nullopt; };  // an enum holds only named values
    return e;
  }
  // Free text (a path, a method spelling); `rule` documents what is accepted.
  template <class F>
  Entry& text(std::string key, F f, std::string unit, std::string doc) {
    Entry& e = add(std::move(key), "string", option_yaml_value(get(T{}, f)), "text", std::move(unit), std::move(doc));
    e.read = [f](const Settings& s, const std::string& k, T& o) {
      auto& v = std::invoke(f, o);
      v = s.get_string_or(k, v);
    };
    e.problem = [](T&) { return std::nullopt; };
    return e;
  }

  // Rules between options (min < max); throws SettingsError naming the key.
  void cross_check(std::function<void(const T&)> c) { cross_ = std::move(c); }

  // Reads every option of the table from `s` on top of `base` (the struct's
  // defaults unless given), then checks them. `key_for` maps a declared key to
  // the one to read (ORB-SLAM3's Camera1.* aliases); identity when empty.
  // Throws SettingsError naming the key and the file.
  T read(const Settings& s, T base = T{},
         const std::function<std::string(const std::string&)>& key_for = {}) const {
    for (const Entry& e : entries_) {
      const std::string key = key_for ? key_for(e.doc.key) : e.doc.key;
      // The key as given, else the first deprecated spelling present.
      std::string from = key;
      if (!s.has(key))
        for (const auto& old : e.doc.deprecated_keys)
          if (s.has(old)) {
            from = old;
            break;
          }
      if (from != key)
        s.warn_deprecated(from, key);
      else if (e.is_required && !s.has(key))
        s.get_string(key);  // throws: "is required but missing"
      e.read(s, from, base);
      if (from != key) s.move_effective(from, key);
    }
    try {
      check_cross(base);
    } catch (const SettingsError& err) {
      throw SettingsError(fmt::format("settings '{}': {}", s.source(), err.what()));
    }
    return base;
  }

  // Throws SettingsError naming the first key whose value is out of range,
  // or that breaks a rule between options.
  void check(const T& o) const {
    T copy = o;
    for (const Entry& e : entries_)
      if (auto p = e.problem(copy)) throw SettingsError(fmt::format("key '{}' {}", e.doc.key, *p));
    check_cross(o);
  }

  OptionSection section() const {
    OptionSection s{title_, intro_, {}};
    for (const Entry& e : entries_) s.options.push_back(e.doc);
    return s;
  }
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  template <class F>
  static auto get(T o, F f) {
    return std::invoke(f, o);
  }

  template <class V, class F>
  Entry& number(std::string key, F f, OptionRange r, std::string unit, std::string doc, const char* kind) {
    static_assert(std::is_same_v<std::decay_t<decltype(std::invoke(f, std::declval<T&>()))>, V>,
                  "the field's type does not match the option's kind");
    Entry& e = add(std::move(key), kind, option_yaml_value(get(T{}, f)), r.text(), std::move(unit), std::move(doc));
    e.range = r;
    e.read = [f, r](const Settings& s, const std::string& k, T& o) {
      V& v = std::invoke(f, o);
      if constexpr (std::is_same_v<V, int>)
        v = s.get_int_or(k, v);
      else if constexpr (std::is_same_v<V, uint64_t>)
        v = static_cast<uint64_t>(s.get_int_or(k, static_cast<int>(v), 0));
      else
        v = s.get_double_or(k, v);
      if (!r.contains(static_cast<double>(v)))
        throw SettingsError(
            fmt::format("settings '{}': key '{}' is {} but must be {}", s.source(), k, option_yaml_value(v), r.text()));
    };
    e.problem = [f, r](T& o) -> std::optional<std::string> {
      const V v = std::invoke(f, o);
      if (r.contains(static_cast<double>(v))) return std::nullopt;
      return fmt::format("is {} but must be {}", option_yaml_value(v), r.text());
    };
    return e;
  }

  Entry& add(std::string key, const char* kind, std::string def, std::string range, std::string unit,
             std::string doc) {
    for (const Entry& e : entries_) SEAMESH_CHECK(e.doc.key != key, "option declared twice: " + key);
    Entry e;
    e.doc = OptionDoc{std::move(key), kind, std::move(def), std::move(range), std::move(unit), std::move(doc), {}};
    entries_.push_back(std::move(e));
    return entries_.back();
  }

  void check_cross(const T& o) const {
    if (cross_) cross_(o);
  }

  std::string title_, intro_;
  std::vector<Entry> entries_;
  std::function<void(const T&)> cross_;
};

// `seamesh settings` output: every option at its default, as a commented
// %YAML:1.0 file that Settings::load reads back (required keys commented out).
std::string options_yaml(const std::vector<OptionSection>& sections);
// The same as Markdown: per section a heading, its intro and a table.
std::string options_markdown(const std::vector<OptionSection>& sections);

}  // namespace seamesh
