// A plugin option as a host holds it before handing it to a plugin: the text of one value, or of
// each element of a list, and whether the config wrote a list (a list for a single-valued option is
// an error the host reports; the plugin receives a list's key once per element).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace ccgs::plugin {

struct OptionValue {
  std::vector<std::string> values;  // one for a single value; the elements for a list
  bool is_list = false;

  OptionValue() = default;
  OptionValue(std::string value) : values{std::move(value)} {}  // NOLINT: a plain value is the common case
  OptionValue(const char* value) : values{value} {}             // NOLINT
  static OptionValue List(std::vector<std::string> elements) {
    OptionValue v;
    v.values = std::move(elements);
    v.is_list = true;
    return v;
  }
  bool operator==(const OptionValue&) const = default;
};

using OptionMap = std::map<std::string, OptionValue>;

}  // namespace ccgs::plugin
