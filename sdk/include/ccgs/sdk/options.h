// Plugin options: one typed table per plugin. Each option is declared once — key, the member of
// the plugin's options struct it sets, its type, range or choices, and help — and everything else
// comes from that table: parsing with range checks (no silent narrowing), unknown-key rejection,
// the help text (defaults rendered from the struct's own initialisers), and the C description the
// descriptor carries so that a host can check a config's options before it creates anything.
//
//   struct MyOptions { double threshold = 0.5; std::int64_t min_area = 16; };
//   const ccgs::sdk::OptionSchema<MyOptions>& MySchema() {
//     static const ccgs::sdk::OptionSchema<MyOptions> schema{
//         ccgs::sdk::Number("threshold", &MyOptions::threshold, ccgs::sdk::Between(0, 1), "score cut-off"),
//         ccgs::sdk::Int("min_area", &MyOptions::min_area, 1, 1 << 20, "smallest mask kept, in pixels")};
//     return schema;
//   }
//
// Values arrive as text (a YAML scalar as written); a list option arrives as one value per
// element. Every check below is shared by the plugin (when it parses) and the host (when it checks
// a config against the descriptor), so both say the same thing.
#pragma once

#include "ccgs/sdk/cxx20.h"  // first: it stops a pre-C++20 build with a plain message

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <limits>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "ccgs/sdk/version.h"

extern "C" {

// Option types as they travel in the descriptor.
enum {
  CCGS_OPTION_INT = 1,     // 64-bit signed integer with an inclusive range
  CCGS_OPTION_NUMBER = 2,  // finite double with a range (each end open or closed)
  CCGS_OPTION_BOOL = 3,    // true/false (also yes/no, on/off, 1/0)
  CCGS_OPTION_TEXT = 4,    // any text (paths, names)
  CCGS_OPTION_CHOICE = 5,  // one of `choices`
  CCGS_OPTION_LIST = 6     // zero or more values of `element_type` (INT, NUMBER or TEXT), each in range
};
enum {
  CCGS_OPTION_REQUIRED = 1u << 0,  // no default: the option must be given
  CCGS_OPTION_MIN_OPEN = 1u << 1,  // NUMBER: value > min (else >= min)
  CCGS_OPTION_MAX_OPEN = 1u << 2   // NUMBER: value < max (else <= max)
};

// One option as the host sees it. Strings live as long as the plugin library is loaded.
struct CcgsOptionSpec {
  const char* key;
  std::uint32_t type;          // CCGS_OPTION_INT …
  std::uint32_t element_type;  // LIST: the elements' type; 0 otherwise
  std::uint32_t flags;         // CCGS_OPTION_REQUIRED | …
  std::int64_t int_min, int_max;
  double min, max;
  const char* choices;        // CHOICE: names separated by '|'; "" otherwise
  const char* default_value;  // the default as YAML would write it; "" when required
  const char* help;
};
}

namespace ccgs::sdk {

enum class OptionType : std::uint32_t {
  kInt = CCGS_OPTION_INT,
  kNumber = CCGS_OPTION_NUMBER,
  kBool = CCGS_OPTION_BOOL,
  kText = CCGS_OPTION_TEXT,
  kChoice = CCGS_OPTION_CHOICE,
  kList = CCGS_OPTION_LIST
};

// A NUMBER option's range; build one with AtLeast, Above, Between or Fraction.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;
};
inline Range AnyNumber() { return {}; }
inline Range AtLeast(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }
inline Range Above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, false}; }
inline Range Between(double lo, double hi) { return {lo, hi, false, false}; }
inline Range Fraction() { return Between(0, 1); }

namespace detail {

// Shortest text that reads back as the same double, so help and --json show 0.2, not 0.20000000000000001.
inline std::string FormatNumber(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char text[40];
  if (value == std::floor(value) && std::fabs(value) < 1e15) {  // whole numbers as written: 30000, not 3e+04
    std::snprintf(text, sizeof text, "%.0f", value);
    return text;
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(text, sizeof text, "%.*g", precision, value);
    if (std::strtod(text, nullptr) == value) break;
  }
  return text;
}

inline bool ParseInt64(const std::string& raw, std::int64_t* out) {
  if (raw.empty() || raw.front() == ' ') return false;
  errno = 0;
  char* end = nullptr;
  const long long value = std::strtoll(raw.c_str(), &end, 10);
  if (*end != '\0' || errno == ERANGE) return false;
  *out = value;
  return true;
}

// ERANGE from a value too large to represent means "out of range", not "not a number".
enum class NumberParse { kOk, kNotANumber, kOverflow };
inline NumberParse ParseDouble(const std::string& raw, double* out) {
  if (raw.empty() || raw.front() == ' ') return NumberParse::kNotANumber;
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(raw.c_str(), &end);
  if (*end != '\0') return NumberParse::kNotANumber;
  if (!std::isfinite(value)) return errno == ERANGE ? NumberParse::kOverflow : NumberParse::kNotANumber;
  *out = value;  // an underflow to 0 or a denormal is a value, not an error
  return NumberParse::kOk;
}

inline bool ParseBool(const std::string& raw, bool* out) {
  if (raw == "true" || raw == "yes" || raw == "on" || raw == "1") return *out = true, true;
  if (raw == "false" || raw == "no" || raw == "off" || raw == "0") return *out = false, true;
  return false;
}

}  // namespace detail

// An option's description with owned strings: what the plugin declares, and what the host reads
// back from a descriptor. Problem() is the one place a value is judged.
struct OptionSpec {
  std::string key;
  OptionType type = OptionType::kText;
  OptionType element_type = OptionType::kText;  // lists only
  bool required = false;
  std::int64_t int_min = std::numeric_limits<std::int64_t>::min();
  std::int64_t int_max = std::numeric_limits<std::int64_t>::max();
  Range range;
  std::vector<std::string> choices;
  std::string default_value;
  std::string help;

  // "int64", "double", "bool", "string", "enum", "list of double" — the names --json uses.
  std::string TypeName() const { return type == OptionType::kList ? "list of " + Name(element_type) : Name(type); }

  // What a valid value is, e.g. "an integer in [1, 10000000]", "a number > 0", "one of a, b".
  std::string Expected() const {
    switch (type == OptionType::kList ? element_type : type) {
      case OptionType::kInt: return Suffixed("an integer", IntRangeText());
      case OptionType::kNumber: return Suffixed("a number", NumberRangeText());
      case OptionType::kBool: return "true or false";
      case OptionType::kChoice: {
        std::string names;
        for (const auto& c : choices) names += (names.empty() ? "" : ", ") + c;
        return "one of " + names;
      }
      default: return "text";
    }
  }

  // The range alone ("[1, 64]", ">= 0", ""), for listings.
  std::string RangeText() const {
    const OptionType t = type == OptionType::kList ? element_type : type;
    return t == OptionType::kInt ? IntRangeText() : t == OptionType::kNumber ? NumberRangeText() : "";
  }

  // Empty when `raw` is a valid single value (or list element) of this option; otherwise the
  // problem, worded to follow the option's name: "must be an integer in [1, 64], got '99'".
  std::string Problem(const std::string& raw) const {
    const OptionType t = type == OptionType::kList ? element_type : type;
    bool good = true;
    if (t == OptionType::kInt) {
      std::int64_t value = 0;
      good = detail::ParseInt64(raw, &value) && value >= int_min && value <= int_max;
    } else if (t == OptionType::kNumber) {
      double value = 0;
      good = detail::ParseDouble(raw, &value) == detail::NumberParse::kOk && InRange(value);
    } else if (t == OptionType::kBool) {
      bool value = false;
      good = detail::ParseBool(raw, &value);
    } else if (t == OptionType::kChoice) {
      good = false;
      for (const auto& c : choices) good = good || c == raw;
    }
    return good ? std::string() : "must be " + Expected() + ", got '" + raw + "'";
  }

  // Empty when `values` (one per element; `as_list` when the config wrote a list) are a valid
  // setting of this option; otherwise the problem.
  std::string Problem(const std::vector<std::string>& values, bool as_list) const {
    if (type != OptionType::kList) {
      if (as_list) return "must be a single value (" + Expected() + "), not a list";
      if (values.size() != 1) return "is given more than once";
      return Problem(values.front());
    }
    for (std::size_t i = 0; i < values.size(); ++i) {
      const std::string problem = Problem(values[i]);
      if (!problem.empty()) return "element " + std::to_string(i + 1) + " " + problem;
    }
    return {};
  }

  // "key=default: help" (or "key=(required): help"), one line of the plugin's help text.
  std::string HelpLine() const {
    return key + "=" + (required ? std::string("(required)") : default_value) + ": " + help;
  }

  bool InRange(double value) const {
    return (range.min_open ? value > range.min : value >= range.min) &&
           (range.max_open ? value < range.max : value <= range.max);
  }

 private:
  static std::string Name(OptionType t) {
    switch (t) {
      case OptionType::kInt: return "int64";
      case OptionType::kNumber: return "double";
      case OptionType::kBool: return "bool";
      case OptionType::kChoice: return "enum";
      case OptionType::kList: return "list";
      default: return "string";
    }
  }
  static std::string Suffixed(const std::string& what, const std::string& range) {
    return range.empty() ? what : what + (range[0] == '[' || range[0] == '(' ? " in " : " ") + range;
  }
  // Built by appending: gcc 12 warns falsely (-Wrestrict) on `"literal" + std::string&&`.
  std::string IntRangeText() const {
    constexpr auto lo = std::numeric_limits<std::int64_t>::min(), hi = std::numeric_limits<std::int64_t>::max();
    std::string text;
    if (int_min == lo && int_max == hi) return text;
    if (int_max == hi) return text.append(">= ").append(std::to_string(int_min));
    if (int_min == lo) return text.append("<= ").append(std::to_string(int_max));
    return text.append("[").append(std::to_string(int_min)).append(", ").append(std::to_string(int_max)).append("]");
  }
  std::string NumberRangeText() const {
    const bool low = std::isfinite(range.min), high = std::isfinite(range.max);
    std::string text;
    if (!low && !high) return text;
    if (!high) return text.append(range.min_open ? "> " : ">= ").append(detail::FormatNumber(range.min));
    if (!low) return text.append(range.max_open ? "< " : "<= ").append(detail::FormatNumber(range.max));
    return text.append(range.min_open ? "(" : "[")
        .append(detail::FormatNumber(range.min))
        .append(", ")
        .append(detail::FormatNumber(range.max))
        .append(range.max_open ? ")" : "]");
  }
};

// Reads a descriptor's C description back into an OptionSpec (the host's side).
inline OptionSpec SpecFromC(const CcgsOptionSpec& c) {
  auto text = [](const char* s) { return std::string(s ? s : ""); };
  OptionSpec spec;
  spec.key = text(c.key);
  spec.type = static_cast<OptionType>(c.type);
  spec.element_type = static_cast<OptionType>(c.element_type);
  spec.required = (c.flags & CCGS_OPTION_REQUIRED) != 0;
  spec.int_min = c.int_min;
  spec.int_max = c.int_max;
  spec.range = {c.min, c.max, (c.flags & CCGS_OPTION_MIN_OPEN) != 0, (c.flags & CCGS_OPTION_MAX_OPEN) != 0};
  const std::string choices = text(c.choices);
  for (std::size_t start = 0; !choices.empty() && start <= choices.size();) {
    const std::size_t bar = std::min(choices.find('|', start), choices.size());
    spec.choices.push_back(choices.substr(start, bar - start));
    start = bar + 1;
  }
  spec.default_value = text(c.default_value);
  spec.help = text(c.help);
  return spec;
}

// One declared option of an options struct S: its spec and how to set and show the member.
template <typename S>
class Option {
 public:
  // Marks the option as having no default: a config must give it.
  Option Required() && {
    spec_.required = true;
    return std::move(*this);
  }
  const OptionSpec& spec() const { return spec_; }

  // The factories below build options; they are the only way to make one.
  template <typename T, typename M>
  friend Option<T> Int(const char* key, M T::*member, std::int64_t lo, std::int64_t hi, const char* help);
  template <typename T, typename M>
  friend Option<T> Number(const char* key, M T::*member, Range range, const char* help);
  template <typename T>
  friend Option<T> Flag(const char* key, bool T::*member, const char* help);
  template <typename T, typename M>
  friend Option<T> Text(const char* key, M T::*member, const char* help);
  template <typename T, typename M>
  friend Option<T> Choice(const char* key, M T::*member, std::initializer_list<std::pair<const char*, M>> choices,
                          const char* help);
  template <typename T, typename E>
  friend Option<T> List(const char* key, std::vector<E> T::*member, const char* help);

  // An option of a base struct B of S, as an option of S (for a schema that extends B's schema).
  template <typename B, typename = std::enable_if_t<std::is_base_of_v<B, S> && !std::is_same_v<B, S>>>
  Option(const Option<B>& base)  // NOLINT(google-explicit-constructor): a derived struct's option is a base's
      : spec_(base.spec_),
        assign_([f = base.assign_](S& s, const std::vector<std::string>& v) { f(s, v); }),
        show_([f = base.show_](const S& s) { return f(s); }) {}

  // Sets the member from values that Problem() accepted.
  void Assign(S& target, const std::vector<std::string>& values) const { assign_(target, values); }
  // The member's current value as text (how the default is shown).
  std::string Show(const S& source) const { return show_(source); }

 private:
  template <typename>
  friend class Option;
  Option() = default;
  OptionSpec spec_;
  std::function<void(S&, const std::vector<std::string>&)> assign_;
  std::function<std::string(const S&)> show_;
};

// An integer member (int, std::int64_t, std::uint64_t, …) in [lo, hi]; the range is also clipped
// to what the member can hold, so no value is ever narrowed.
template <typename S, typename M>
Option<S> Int(const char* key, M S::*member, std::int64_t lo, std::int64_t hi, const char* help) {
  static_assert(std::is_integral_v<M> && !std::is_same_v<M, bool>, "Int needs an integer member");
  Option<S> o;
  o.spec_.key = key;
  o.spec_.type = OptionType::kInt;
  o.spec_.int_min = std::max<std::int64_t>(lo, static_cast<std::int64_t>(std::numeric_limits<M>::min()));
  const auto member_max = static_cast<std::uint64_t>(std::numeric_limits<M>::max());
  o.spec_.int_max = member_max > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
                        ? hi
                        : std::min<std::int64_t>(hi, static_cast<std::int64_t>(member_max));
  o.spec_.help = help;
  o.assign_ = [member](S& s, const std::vector<std::string>& v) {
    std::int64_t value = 0;
    detail::ParseInt64(v.front(), &value);
    s.*member = static_cast<M>(value);
  };
  o.show_ = [member](const S& s) { return std::to_string(s.*member); };
  return o;
}

// A floating-point member (double or float), finite and within `range`.
template <typename S, typename M>
Option<S> Number(const char* key, M S::*member, Range range, const char* help) {
  static_assert(std::is_floating_point_v<M>, "Number needs a floating-point member");
  Option<S> o;
  o.spec_.key = key;
  o.spec_.type = OptionType::kNumber;
  o.spec_.range = range;
  o.spec_.help = help;
  o.assign_ = [member](S& s, const std::vector<std::string>& v) {
    double value = 0;
    detail::ParseDouble(v.front(), &value);
    s.*member = static_cast<M>(value);
  };
  o.show_ = [member](const S& s) { return detail::FormatNumber(static_cast<double>(s.*member)); };
  return o;
}

template <typename S>
Option<S> Flag(const char* key, bool S::*member, const char* help) {
  Option<S> o;
  o.spec_.key = key;
  o.spec_.type = OptionType::kBool;
  o.spec_.help = help;
  o.assign_ = [member](S& s, const std::vector<std::string>& v) { detail::ParseBool(v.front(), &(s.*member)); };
  o.show_ = [member](const S& s) { return std::string(s.*member ? "true" : "false"); };
  return o;
}

// A text member: std::string or anything made from one (std::filesystem::path).
template <typename S, typename M>
Option<S> Text(const char* key, M S::*member, const char* help) {
  Option<S> o;
  o.spec_.key = key;
  o.spec_.type = OptionType::kText;
  o.spec_.help = help;
  o.assign_ = [member](S& s, const std::vector<std::string>& v) { s.*member = M(v.front()); };
  o.show_ = [member](const S& s) {
    if constexpr (std::is_same_v<M, std::filesystem::path>) {
      return (s.*member).string();
    } else {
      return std::string(s.*member);
    }
  };
  return o;
}

// A member of any type that takes one of the named values (an enum, or a string with fixed names).
template <typename S, typename M>
Option<S> Choice(const char* key, M S::*member, std::initializer_list<std::pair<const char*, M>> choices,
                 const char* help) {
  Option<S> o;
  o.spec_.key = key;
  o.spec_.type = OptionType::kChoice;
  o.spec_.help = help;
  std::vector<std::pair<std::string, M>> table;
  for (const auto& [name, value] : choices) {
    o.spec_.choices.emplace_back(name);
    table.emplace_back(name, value);
  }
  o.assign_ = [member, table](S& s, const std::vector<std::string>& v) {
    for (const auto& [name, value] : table) {
      if (name == v.front()) s.*member = value;
    }
  };
  o.show_ = [member, table](const S& s) {
    for (const auto& [name, value] : table) {
      if (value == s.*member) return name;
    }
    return std::string();
  };
  return o;
}

// A list member: std::vector of std::int64_t, double or std::string.
template <typename S, typename E>
Option<S> List(const char* key, std::vector<E> S::*member, const char* help) {
  Option<S> o;
  o.spec_.key = key;
  o.spec_.type = OptionType::kList;
  o.spec_.element_type = std::is_same_v<E, std::int64_t> ? OptionType::kInt
                         : std::is_same_v<E, double>     ? OptionType::kNumber
                                                         : OptionType::kText;
  static_assert(std::is_same_v<E, std::int64_t> || std::is_same_v<E, double> || std::is_same_v<E, std::string>,
                "List needs a std::vector of std::int64_t, double or std::string");
  o.spec_.help = help;
  o.assign_ = [member](S& s, const std::vector<std::string>& v) {
    (s.*member).clear();
    for (const auto& raw : v) {
      if constexpr (std::is_same_v<E, std::int64_t>) {
        std::int64_t value = 0;
        detail::ParseInt64(raw, &value);
        (s.*member).push_back(value);
      } else if constexpr (std::is_same_v<E, double>) {
        double value = 0;
        detail::ParseDouble(raw, &value);
        (s.*member).push_back(value);
      } else {
        (s.*member).push_back(raw);
      }
    }
  };
  o.show_ = [member](const S& s) {
    std::string text = "[";
    for (const auto& e : s.*member) {
      if (text.size() > 1) text += ", ";
      if constexpr (std::is_same_v<E, std::string>) {
        text += e;
      } else if constexpr (std::is_same_v<E, double>) {
        text += detail::FormatNumber(e);
      } else {
        text += std::to_string(e);
      }
    }
    return text + "]";
  };
  return o;
}

// The options a stage with no options takes.
struct NoOptions {};

// The table of a plugin's options. Build it once (a function-local static) and hand it to
// CCGS_PLUGIN; the plugin's class is then constructed from the parsed struct.
template <typename S>
class OptionSchema {
 public:
  using Options = S;

  OptionSchema() : OptionSchema(std::initializer_list<Option<S>>{}) {}
  OptionSchema(std::initializer_list<Option<S>> options) : options_(options) { Describe(); }
  // The options of a base struct's schema followed by `more`, for a plugin whose options struct
  // derives from an algorithm's (struct PluginOptions : AlgorithmOptions { std::string dir; }).
  template <typename B>
  OptionSchema(const OptionSchema<B>& base, std::initializer_list<Option<S>> more)
      : options_(base.options().begin(), base.options().end()) {
    options_.insert(options_.end(), more.begin(), more.end());
    Describe();
  }
  OptionSchema(const OptionSchema&) = delete;  // the C description points into this object
  OptionSchema& operator=(const OptionSchema&) = delete;

  const std::vector<Option<S>>& options() const { return options_; }
  const std::vector<OptionSpec>& specs() const { return specs_; }
  std::span<const CcgsOptionSpec> c_specs() const { return c_specs_; }
  // Parses key/value pairs (a list option's key once per element) into S, starting from S's
  // defaults. Throws std::invalid_argument naming the option: a bad value, an unknown key (with
  // the known ones), a missing required option.
  S Parse(const std::vector<std::pair<std::string, std::string>>& pairs) const {
    std::map<std::string, std::vector<std::string>> given;
    for (const auto& [key, value] : pairs) given[key].push_back(value);
    std::string unknown;
    for (const auto& [key, values] : given) {
      if (Index(key) < 0) unknown += (unknown.empty() ? "'" : ", '") + key + "'";
    }
    if (!unknown.empty()) throw std::invalid_argument("unknown option " + unknown + " (known options: " + Known() + ")");
    S result{};
    for (std::size_t i = 0; i < specs_.size(); ++i) {
      const auto it = given.find(specs_[i].key);
      if (it == given.end()) {
        if (specs_[i].required) {
          throw std::invalid_argument("option '" + specs_[i].key + "' is required: " + specs_[i].help);
        }
        continue;
      }
      const std::string problem = specs_[i].Problem(it->second, false);
      if (!problem.empty()) throw std::invalid_argument("option '" + specs_[i].key + "' " + problem);
      options_[i].Assign(result, it->second);
    }
    return result;
  }

  // Checks a struct filled in code (not parsed) against the declared ranges: the same message a
  // config would get. Throws std::invalid_argument naming the first bad member.
  void Check(const S& values) const {
    for (std::size_t i = 0; i < specs_.size(); ++i) {
      if (specs_[i].type == OptionType::kText || specs_[i].type == OptionType::kList) continue;
      const std::string problem = specs_[i].Problem(options_[i].Show(values));
      if (!problem.empty()) throw std::invalid_argument("option '" + specs_[i].key + "' " + problem);
    }
  }

  // One HelpLine() per option, in declaration order.
  std::string Help() const {
    std::string text;
    for (const auto& s : specs_) text += (text.empty() ? "" : "\n") + s.HelpLine();
    return text;
  }

 private:
  // Fills the specs (defaults rendered from a default-constructed S) and their C mirror.
  void Describe() {
    const S defaults{};
    for (auto& option : options_) specs_.push_back(option.spec());
    for (std::size_t i = 0; i < options_.size(); ++i) {
      if (!specs_[i].required) specs_[i].default_value = options_[i].Show(defaults);
      std::string choices;
      for (const auto& c : specs_[i].choices) choices += (choices.empty() ? "" : "|") + c;
      choice_texts_.push_back(choices);
    }
    for (std::size_t i = 0; i < specs_.size(); ++i) {
      const OptionSpec& s = specs_[i];
      const std::uint32_t flags = (s.required ? std::uint32_t(CCGS_OPTION_REQUIRED) : 0u) |
                                  (s.range.min_open ? std::uint32_t(CCGS_OPTION_MIN_OPEN) : 0u) |
                                  (s.range.max_open ? std::uint32_t(CCGS_OPTION_MAX_OPEN) : 0u);
      c_specs_.push_back({s.key.c_str(), static_cast<std::uint32_t>(s.type),
                          s.type == OptionType::kList ? static_cast<std::uint32_t>(s.element_type) : 0u, flags,
                          s.int_min, s.int_max, s.range.min, s.range.max, choice_texts_[i].c_str(),
                          s.default_value.c_str(), s.help.c_str()});
    }
  }
  int Index(const std::string& key) const {
    for (std::size_t i = 0; i < specs_.size(); ++i) {
      if (specs_[i].key == key) return static_cast<int>(i);
    }
    return -1;
  }
  std::string Known() const {
    std::string known;
    for (const auto& s : specs_) known += (known.empty() ? "" : ", ") + s.key;
    return known.empty() ? "none" : known;
  }

  std::vector<Option<S>> options_;
  std::vector<OptionSpec> specs_;
  std::vector<std::string> choice_texts_;
  std::vector<CcgsOptionSpec> c_specs_;
};

// The schema of a stage without options.
inline const OptionSchema<NoOptions>& NoOptionSchema() {
  static const OptionSchema<NoOptions> schema;
  return schema;
}

}  // namespace ccgs::sdk
