// Plugin options: the string map a plugin's factory receives, with typed getters that name the
// option at fault and a check that reports keys the plugin did not ask for.
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

namespace ccgs::sdk {

class PluginOptions {
 public:
  PluginOptions() = default;
  explicit PluginOptions(std::map<std::string, std::string> values) : values_(std::move(values)) {}

  bool Has(const std::string& key) const { return values_.count(key) != 0; }
  const std::map<std::string, std::string>& values() const { return values_; }

  std::string GetString(const std::string& key, const std::string& fallback) {
    const std::string* raw = Find(key);
    return raw ? *raw : fallback;
  }

  double GetDouble(const std::string& key, double fallback) {
    const std::string* raw = Find(key);
    if (!raw) return fallback;
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(raw->c_str(), &end);
    if (raw->empty() || *end != '\0' || errno == ERANGE) Fail(key, *raw, "a number");
    return value;
  }

  std::int64_t GetInt(const std::string& key, std::int64_t fallback) {
    const std::string* raw = Find(key);
    if (!raw) return fallback;
    errno = 0;
    char* end = nullptr;
    const long long value = std::strtoll(raw->c_str(), &end, 10);
    if (raw->empty() || *end != '\0' || errno == ERANGE) Fail(key, *raw, "an integer");
    return value;
  }

  bool GetBool(const std::string& key, bool fallback) {
    const std::string* raw = Find(key);
    if (!raw) return fallback;
    if (*raw == "true" || *raw == "1" || *raw == "yes" || *raw == "on") return true;
    if (*raw == "false" || *raw == "0" || *raw == "no" || *raw == "off") return false;
    Fail(key, *raw, "true or false");
    return fallback;
  }

  // Like GetDouble but also checks lo <= value <= hi.
  double GetDoubleInRange(const std::string& key, double fallback, double lo, double hi) {
    const double value = GetDouble(key, fallback);
    if (!(value >= lo && value <= hi)) {
      throw std::invalid_argument("option '" + key + "': " + std::to_string(value) + " is outside [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return value;
  }

  // Throws naming every key that no getter asked for, and the keys that are known.
  void CheckAllUsed() const {
    std::string unknown;
    for (const auto& [key, value] : values_) {
      if (!used_.count(key)) unknown += (unknown.empty() ? "'" : ", '") + key + "'";
    }
    if (unknown.empty()) return;
    std::string known;
    for (const auto& key : used_) known += (known.empty() ? "" : ", ") + key;
    throw std::invalid_argument("unknown option " + unknown + " (known options: " +
                                (known.empty() ? std::string("none") : known) + ")");
  }

 private:
  const std::string* Find(const std::string& key) {
    used_.insert(key);
    auto it = values_.find(key);
    return it == values_.end() ? nullptr : &it->second;
  }
  [[noreturn]] static void Fail(const std::string& key, const std::string& raw, const char* expected) {
    throw std::invalid_argument("option '" + key + "': expected " + expected + ", got '" + raw + "'");
  }

  std::map<std::string, std::string> values_;
  std::set<std::string> used_;
};

}  // namespace ccgs::sdk
