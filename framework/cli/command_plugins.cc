// `ccgs plugins`: lists the plugins the host found (and what it skipped or refused).
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

#include "framework/cli/command.h"
#include "framework/cli/plugin_loading.h"

namespace ccgs::cli {
namespace {

// One option of a plugin's table as --json lists it: the type names of sdk::OptionSpec, the
// default as text (absent when required), the range as numbers (absent when unbounded).
nlohmann::json OptionJson(const sdk::OptionSpec& spec) {
  nlohmann::json j = {{"key", spec.key}, {"type", spec.TypeName()}, {"required", spec.required}, {"help", spec.help}};
  if (!spec.required) j["default"] = spec.default_value;
  const sdk::OptionType type = spec.type == sdk::OptionType::kList ? spec.element_type : spec.type;
  if (type == sdk::OptionType::kInt) {
    if (spec.int_min != std::numeric_limits<std::int64_t>::min()) j["min"] = spec.int_min;
    if (spec.int_max != std::numeric_limits<std::int64_t>::max()) j["max"] = spec.int_max;
  } else if (type == sdk::OptionType::kNumber) {
    if (std::isfinite(spec.range.min)) j[spec.range.min_open ? "above" : "min"] = spec.range.min;
    if (std::isfinite(spec.range.max)) j[spec.range.max_open ? "below" : "max"] = spec.range.max;
  } else if (type == sdk::OptionType::kChoice) {
    j["choices"] = spec.choices;
  }
  if (!spec.RangeText().empty()) j["range"] = spec.RangeText();
  return j;
}

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  auto json = std::make_shared<bool>(false);
  command.add_flag("--json", *json, "Machine-readable list");
  return [&global, json]() {
    const auto host = LoadPlugins(global);
    // A refused plugin (another ABI, a newer API) is an error: its stages would not run.
    std::size_t refused = 0;
    for (const auto& d : host->diagnostics()) refused += d.level == plugin::Diagnostic::Level::kRefused;
    if (*json) {
      nlohmann::json list = nlohmann::json::array();
      for (const auto& p : host->plugins()) {
        nlohmann::json options = nlohmann::json::array();
        for (const auto& spec : p.options) options.push_back(OptionJson(spec));
        list.push_back({{"id", p.id},
                        {"kind", p.kind},
                        {"version", p.version},
                        {"abi_version", p.abi_version},
                        {"api_version", p.api_version},
                        {"compiler", p.abi.compiler},
                        {"abi", p.abi.Summary()},
                        {"description", p.description},
                        {"options", options},
                        {"file", p.file.string()}});
      }
      nlohmann::json problems = nlohmann::json::array();
      for (const auto& d : host->diagnostics()) {
        problems.push_back({{"file", d.file.string()},
                            {"level", d.level == plugin::Diagnostic::Level::kRefused   ? "refused"
                                      : d.level == plugin::Diagnostic::Level::kWarning ? "warning"
                                                                                       : "skipped"},
                            {"message", d.message}});
      }
      std::printf("%s\n", nlohmann::json{{"plugins", list}, {"problems", problems}}.dump(2).c_str());
      return refused > 0 ? 1 : 0;
    }
    std::printf("%-40s %-10s %-8s %-7s %s\n", "id", "kind", "version", "abi/api", "file");
    for (const auto& p : host->plugins()) {
      const std::string abi_api = std::to_string(p.abi_version) + "/" + std::to_string(p.api_version);
      std::printf("%-40s %-10s %-8s %-7s %s\n", p.id.c_str(), p.kind.c_str(), p.version.c_str(), abi_api.c_str(),
                  p.file.string().c_str());
    }
    std::size_t warned = 0;
    for (const auto& d : host->diagnostics()) warned += d.level == plugin::Diagnostic::Level::kWarning;
    const std::size_t set_aside = host->diagnostics().size() - warned;
    std::printf("%zu plugin%s loaded, %zu file%s skipped or refused", host->plugins().size(),
                host->plugins().size() == 1 ? "" : "s", set_aside, set_aside == 1 ? "" : "s");
    if (warned > 0) std::printf(", %zu warning%s", warned, warned == 1 ? "" : "s");
    std::printf("\n");
    if (refused > 0) {
      std::fprintf(stderr, "error: %zu plugin%s refused (see above)\n", refused, refused == 1 ? " was" : "s were");
      return 1;
    }
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(plugins, "plugins", "List the plugins found (id, kind, version, ABI/API, file)", Setup);

}  // namespace ccgs::cli
