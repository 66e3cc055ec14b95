// How the `ccgs` tool finds its plugins: the install's plugin folder (relative to the executable),
// CCGS_PLUGIN_PATH, then every --plugin-dir.
#pragma once

#include <filesystem>
#include <memory>

#include "framework/cli/command.h"
#include "framework/plugin/plugin_host.h"

namespace ccgs::cli {

// The plugin folder of this installation (or build tree), found from the executable's location.
std::filesystem::path InstalledPluginDir();

// A host that has scanned the whole search path.
std::unique_ptr<plugin::PluginHost> LoadPlugins(const GlobalOptions& global);

}  // namespace ccgs::cli
