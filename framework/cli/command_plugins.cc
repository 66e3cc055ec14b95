// `ccgs plugins`: lists the plugins the host found (and what it skipped or refused).
#include <cstdio>
#include <nlohmann/json.hpp>

#include "framework/cli/command.h"
#include "framework/cli/plugin_loading.h"

namespace ccgs::cli {
namespace {

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  auto json = std::make_shared<bool>(false);
  command.add_flag("--json", *json, "Machine-readable list");
  return [&global, json]() {
    const auto host = LoadPlugins(global);
    if (*json) {
      nlohmann::json list = nlohmann::json::array();
      for (const auto& p : host->plugins()) {
        list.push_back({{"id", p.id},
                        {"kind", p.kind},
                        {"version", p.version},
                        {"abi_version", p.abi_version},
                        {"api_version", p.api_version},
                        {"toolchain", p.toolchain},
                        {"description", p.description},
                        {"options", p.options_help},
                        {"file", p.file.string()}});
      }
      nlohmann::json problems = nlohmann::json::array();
      for (const auto& d : host->diagnostics()) {
        problems.push_back({{"file", d.file.string()},
                            {"level", d.level == plugin::Diagnostic::Level::kRefused ? "refused" : "skipped"},
                            {"message", d.message}});
      }
      std::printf("%s\n", nlohmann::json{{"plugins", list}, {"problems", problems}}.dump(2).c_str());
      return 0;
    }
    std::printf("%-40s %-10s %-8s %-7s %s\n", "id", "kind", "version", "abi/api", "file");
    for (const auto& p : host->plugins()) {
      const std::string abi_api = std::to_string(p.abi_version) + "/" + std::to_string(p.api_version);
      std::printf("%-40s %-10s %-8s %-7s %s\n", p.id.c_str(), p.kind.c_str(), p.version.c_str(), abi_api.c_str(),
                  p.file.string().c_str());
    }
    std::printf("%zu plugin%s loaded, %zu file%s skipped or refused\n", host->plugins().size(),
                host->plugins().size() == 1 ? "" : "s", host->diagnostics().size(),
                host->diagnostics().size() == 1 ? "" : "s");
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(plugins, "plugins", "List the plugins found (id, kind, version, ABI/API, file)", Setup);

}  // namespace ccgs::cli
