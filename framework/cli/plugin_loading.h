// How the `ccgs` tool finds its plugins: plugin::DefaultSearchPath (the install's plugin folder,
// CCGS_PLUGIN_PATH) followed by every --plugin-dir.
#pragma once

#include <memory>

#include "framework/cli/command.h"
#include "framework/plugin/plugin_host.h"

namespace ccgs::cli {

// A host that has scanned the whole search path.
std::unique_ptr<plugin::PluginHost> LoadPlugins(const GlobalOptions& global);

}  // namespace ccgs::cli
