#include "framework/cli/plugin_loading.h"

#include "framework/plugin/search_path.h"

namespace ccgs::cli {

std::unique_ptr<plugin::PluginHost> LoadPlugins(const GlobalOptions& global) {
  return plugin::LoadPlugins(plugin::DefaultSearchPath(global.plugin_dirs));
}

}  // namespace ccgs::cli
