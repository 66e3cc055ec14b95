#include "framework/plugin/search_path.h"

#include <dlfcn.h>

namespace ccgs::plugin {

std::filesystem::path InstalledPluginDir() {
  Dl_info info{};
  // Any function of this library gives its file; the plugins lie at the same place relative to it
  // in the build tree and in an install.
  if (::dladdr(reinterpret_cast<const void*>(&InstalledPluginDir), &info) == 0 || !info.dli_fname) return {};
  std::error_code error;
  const std::filesystem::path library = std::filesystem::canonical(info.dli_fname, error);
  if (error) return {};
  return (library.parent_path() / CCGS_PLUGIN_DIR_FROM_LIB).lexically_normal();
}

std::vector<std::filesystem::path> DefaultSearchPath(const std::vector<std::string>& extra_dirs) {
  return PluginHost::SearchPath(InstalledPluginDir(), extra_dirs);
}

std::unique_ptr<PluginHost> LoadPlugins(const std::vector<std::filesystem::path>& search_path) {
  auto host = std::make_unique<PluginHost>();
  host->ScanFolders(search_path);
  return host;
}

}  // namespace ccgs::plugin
