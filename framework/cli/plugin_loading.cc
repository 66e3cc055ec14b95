#include "framework/cli/plugin_loading.h"

#include <unistd.h>

#include <climits>

namespace ccgs::cli {
namespace fs = std::filesystem;

fs::path InstalledPluginDir() {
  char buffer[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buffer, sizeof buffer - 1);
  if (n <= 0) return {};
  buffer[n] = '\0';
  return (fs::path(buffer).parent_path() / CCGS_PLUGIN_DIR_FROM_BIN).lexically_normal();
}

std::unique_ptr<plugin::PluginHost> LoadPlugins(const GlobalOptions& global) {
  auto host = std::make_unique<plugin::PluginHost>();
  host->ScanFolders(plugin::PluginHost::SearchPath(InstalledPluginDir(), global.plugin_dirs));
  return host;
}

}  // namespace ccgs::cli
