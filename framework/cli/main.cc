// The `ccgs` command-line tool: global options, --version, and every self-registered subcommand.
// Exit codes: 0 success, 1 runtime failure, 2 usage error, 128 + signal when interrupted (130 for Ctrl-C).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <map>
#include <nlohmann/json.hpp>

#include "ccgs/sdk/version.h"
#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/core/check.h"
#include "framework/core/device.h"
#include "framework/core/interrupt.h"
#include "framework/core/log.h"
#include "framework/core/staged_output.h"
#include "framework/plugin/plugin_host.h"

namespace {

void PrintVersion(bool json) {
  using namespace ccgs;
  const int gpus = core::CudaDeviceCount();
  // What a plugin must match: the host library's own build facts.
  const plugin::AbiFacts abi = plugin::AbiFacts::ThisLibrary();
  if (json) {
    nlohmann::json j = {{"version", CCGS_VERSION},
                        {"sdk_version", sdk::kSdkVersionString},
                        {"abi_version", sdk::kAbiVersion},
                        {"api_version", sdk::kApiVersion},
                        {"abi", abi.Summary()},
                        {"compiler", abi.compiler},
                        {"cuda_compiled_in", core::CudaCompiledIn()},
                        {"cuda_devices", gpus},
                        {"cuda_device_name", core::CudaDeviceName(0)}};
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("ccgs %s\n", CCGS_VERSION);
  std::printf("plugin SDK %s: ABI version %u, API version %u, %s (built with %s)\n", sdk::kSdkVersionString,
              sdk::kAbiVersion, sdk::kApiVersion, abi.Summary().c_str(), abi.compiler.c_str());
  std::printf("CUDA back end: %s", core::CudaCompiledIn() ? "compiled in" : "not compiled in");
  if (core::CudaCompiledIn()) {
    if (gpus > 0)
      std::printf(", GPU usable: %s (%d device%s)", core::CudaDeviceName(0).c_str(), gpus, gpus > 1 ? "s" : "");
    else
      std::printf(", no usable GPU");
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ccgs;
  CLI::App app{"ccgs: consistent, compact 3D Gaussian segmentation fields from posed image sequences"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // global options (--plugin-dir, --quiet) may follow the subcommand
  cli::GlobalOptions global;
  bool version = false;
  bool version_json = false;
  app.add_flag("--version", version, "Print versions (tool, plugin ABI/API and ABI facts, CUDA) and exit");
  app.add_flag("--json", version_json, "With --version: print it as JSON");
  app.add_option("--plugin-dir", global.plugin_dirs, "Also load plugins from this folder (repeatable)")
      ->type_name("DIR");
  app.add_flag("-q,--quiet", global.quiet, "No progress display and no info lines");

  std::map<std::string, CLI::App*> groups;
  std::vector<std::pair<CLI::App*, cli::CommandAction>> actions;
  for (const auto& registration : cli::CommandRegistry()) {
    CLI::App* parent = &app;
    std::string name = registration.name;
    if (const auto space = name.find(' '); space != std::string::npos) {
      const std::string group = name.substr(0, space);
      name = name.substr(space + 1);
      auto it = groups.find(group);
      if (it == groups.end()) {
        CLI::App* g = app.add_subcommand(group, group + " commands");
        g->require_subcommand(1);
        it = groups.emplace(group, g).first;
      }
      parent = it->second;
    }
    CLI::App* command = parent->add_subcommand(name, registration.description);
    actions.emplace_back(command, registration.setup(*command, global));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  if (version) {
    PrintVersion(version_json);
    return 0;
  }
  core::SetQuiet(global.quiet);
  for (auto& [command, action] : actions) {
    if (!command->parsed()) continue;
    try {
      return action();
    } catch (const core::Interrupted& e) {
      std::fprintf(stderr, "interrupted by %s: %s\n", core::SignalName(e.signal()),
                   core::StagedOutput::InUserTerms(e.what()).c_str());
      return 128 + e.signal();
    } catch (const cli::UsageError& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", core::StagedOutput::InUserTerms(e.what()).c_str());
      return 1;
    }
  }
  std::fprintf(stderr, "%s", app.help().c_str());
  return 2;
}
