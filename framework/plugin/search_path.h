// Where plugins are looked for, a concern of the plugin host rather than of any one program: the
// plugin folder of the installation (or build tree) this library belongs to, then each folder of
// CCGS_PLUGIN_PATH, then the folders a program adds (`ccgs --plugin-dir`, a host's own).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "framework/plugin/host_api.h"
#include "framework/plugin/plugin_host.h"

namespace ccgs::plugin {

// <the folder of libccgs_plugin>/ccgs/plugins: lib/ccgs/plugins of the install or the build tree.
CCGS_HOST_API std::filesystem::path InstalledPluginDir();

// InstalledPluginDir(), CCGS_PLUGIN_PATH's folders, then `extra_dirs` (PluginHost::SearchPath).
CCGS_HOST_API std::vector<std::filesystem::path> DefaultSearchPath(const std::vector<std::string>& extra_dirs = {});

// A host that has scanned every folder of `search_path` (see PluginHost::ScanFolders).
CCGS_HOST_API std::unique_ptr<PluginHost> LoadPlugins(const std::vector<std::filesystem::path>& search_path);

}  // namespace ccgs::plugin
