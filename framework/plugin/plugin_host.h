// The plugin host: finds plugin libraries, reads each one's descriptor before creating anything,
// refuses mismatches (ABI, toolchain, newer API) with one line naming the file, skips what is not
// a plugin with a warning, and creates stage objects that keep their library loaded while alive.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ccgs/sdk/sdk.h"

namespace ccgs::plugin {

struct PluginInfo {
  std::string id;
  std::string kind;  // "segmenter" | "pointmap" | "associator" | "optimizer"
  std::string version;
  std::string description;
  std::string options_help;
  std::string toolchain;
  std::uint32_t abi_version = 0;
  std::uint32_t api_version = 0;
  std::filesystem::path file;
};

// Something the host noticed while scanning. kSkipped: not a plugin or a duplicate id (a warning);
// kRefused: a plugin built for something this host cannot load (an error for that file).
struct Diagnostic {
  enum class Level { kSkipped, kRefused };
  Level level = Level::kSkipped;
  std::filesystem::path file;
  std::string message;  // one line, starts with the file name
};

// What the host supports; defaults are this build's SDK. Tests may pretend to be another host.
struct HostRequirements {
  std::uint32_t abi_version = sdk::kAbiVersion;
  std::uint32_t api_version = sdk::kApiVersion;
  std::string toolchain = sdk::kToolchain;
};

using OptionMap = std::map<std::string, std::string>;

class LoadedLibrary;  // a Boost.DLL library kept alive by every object it made

class PluginHost {
 public:
  explicit PluginHost(HostRequirements requirements = {});
  ~PluginHost();
  PluginHost(const PluginHost&) = delete;
  PluginHost& operator=(const PluginHost&) = delete;

  // The folders searched, in order: `install_dir` (the install's plugin folder), each folder of
  // the CCGS_PLUGIN_PATH environment variable (':'-separated), then `extra_dirs` (--plugin-dir).
  static std::vector<std::filesystem::path> SearchPath(const std::filesystem::path& install_dir,
                                                       const std::vector<std::string>& extra_dirs);

  // Loads every shared library in each folder (not recursive), in name order. A missing folder,
  // a file that is not a loadable library or not a plugin, a duplicate id or a refused plugin each
  // becomes a Diagnostic (and a log line); scanning goes on. Never throws for a bad library.
  void ScanFolders(const std::vector<std::filesystem::path>& folders);
  // Loads one library; returns true when it was accepted as a plugin.
  bool LoadLibrary(const std::filesystem::path& file);

  const std::vector<PluginInfo>& plugins() const { return plugins_; }
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }
  const PluginInfo* Find(const std::string& id) const;

  // Creates a stage object. Throws ccgs::Error naming the plugin when the id is unknown, the kind
  // is not the one asked for, or the plugin's factory fails (with the factory's message).
  std::shared_ptr<sdk::Segmenter> CreateSegmenter(const std::string& id, const OptionMap& options = {}) const;
  std::shared_ptr<sdk::PointmapProvider> CreatePointmapProvider(const std::string& id,
                                                                const OptionMap& options = {}) const;
  std::shared_ptr<sdk::Associator> CreateAssociator(const std::string& id, const OptionMap& options = {}) const;
  std::shared_ptr<sdk::GaussianOptimizer> CreateOptimizer(const std::string& id,
                                                          const OptionMap& options = {}) const;

 private:
  struct Entry {
    PluginInfo info;
    const CcgsPluginDescriptor* descriptor = nullptr;
    std::shared_ptr<LoadedLibrary> library;
  };
  void* CreateRaw(const std::string& id, const char* kind, const OptionMap& options,
                  std::shared_ptr<void>* keep_alive, void (**destroy)(void*)) const;
  template <typename Interface>
  std::shared_ptr<Interface> Create(const std::string& id, const OptionMap& options) const;
  void Note(Diagnostic::Level level, const std::filesystem::path& file, const std::string& message);

  HostRequirements requirements_;
  std::vector<Entry> entries_;
  std::vector<PluginInfo> plugins_;
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace ccgs::plugin
