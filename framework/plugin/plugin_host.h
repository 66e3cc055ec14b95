// The plugin host: finds plugin libraries, checks each file's ELF headers before the loader maps
// it, reads each descriptor before creating anything, refuses mismatches (ABI version, the layout
// facts of the standard library, a newer API) with one line naming the file and the difference,
// skips what is not a plugin with a warning, checks options against each plugin's declared table,
// and creates stage objects that keep their library loaded while alive.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ccgs/sdk/sdk.h"
#include "framework/core/check.h"  // ccgs::Error and ccgs::InputError, what PluginHost throws
#include "framework/plugin/host_api.h"
#include "framework/plugin/option_value.h"

namespace ccgs::plugin {

// The facts a plugin's build and this host library must share (see ccgs/sdk/abi.h), with owned
// strings. `compiler` is reported, never compared.
struct CCGS_HOST_API AbiFacts {
  std::string cxx_abi, stdlib, stdlib_abi, container_mode;
  std::uint32_t size_string = 0, align_string = 0, size_vector = 0, align_vector = 0;
  std::uint32_t size_function = 0, align_function = 0, size_span = 0, align_span = 0;
  std::string compiler;

  static AbiFacts FromC(const CcgsAbiFacts& facts);
  // The facts of this library's own build (not of the application that links it).
  static AbiFacts ThisLibrary();
  // Empty when `plugin` can share the SDK's types with this build; else the first difference,
  // e.g. "built with container mode _GLIBCXX_DEBUG (std::vector is 72 bytes), this host with none (24 bytes)".
  std::string Difference(const AbiFacts& plugin) const;
  // "libstdc++/cxx11, itanium" and the container mode when there is one, for listings.
  std::string Summary() const;
};

struct PluginInfo {
  std::string id;
  std::string kind;  // "segmenter" | "pointmap" | "associator" | "optimizer"
  std::string version;
  std::string description;
  std::vector<sdk::OptionSpec> options;  // the plugin's declared option table
  AbiFacts abi;
  std::uint32_t abi_version = 0;
  std::uint32_t api_version = 0;
  std::filesystem::path file;
};

// Something the host noticed while scanning. kSkipped: not a plugin or a duplicate id (a warning);
// kRefused: a plugin built for something this host cannot load (an error for that file).
struct Diagnostic {
  // kWarning: loaded, with something its author should fix (exports outside the SDK).
  enum class Level { kSkipped, kRefused, kWarning };
  Level level = Level::kSkipped;
  std::filesystem::path file;
  std::string message;  // one line, starts with the file name
  std::string plugin_id;  // the id the plugin declares, when it was read before the refusal
};

// What the host supports: this library's SDK versions and ABI facts. Tests may pretend to be
// another host.
struct CCGS_HOST_API HostRequirements {
  std::uint32_t abi_version = 0;
  std::uint32_t api_version = 0;
  AbiFacts abi;
  static HostRequirements ThisLibrary();
};

// An option a config gives that the plugin's table rejects: `message` follows the key, e.g.
// "must be a number, got 'six'", "is required: folder of masks", "is not an option of
// org.x.seg (its options: a, b)".
struct OptionProblem {
  std::string key;
  std::string message;
};

class LoadedLibrary;  // a Boost.DLL library kept alive by every object it made

class CCGS_HOST_API PluginHost {
 public:
  explicit PluginHost(HostRequirements requirements = HostRequirements::ThisLibrary());
  ~PluginHost();
  PluginHost(const PluginHost&) = delete;
  PluginHost& operator=(const PluginHost&) = delete;

  // The folders searched, in order: `install_dir` (the install's plugin folder), each folder of
  // the CCGS_PLUGIN_PATH environment variable (':'-separated), then `extra_dirs` (--plugin-dir).
  static std::vector<std::filesystem::path> SearchPath(const std::filesystem::path& install_dir,
                                                       const std::vector<std::string>& extra_dirs);

  // Loads every shared library in each folder (not recursive), in name order. A missing folder,
  // an entry that cannot be read (a symlink loop, a dangling link, no permission), a file that is
  // not a loadable library (truncated, corrupt) or not a plugin, a duplicate id or a refused
  // plugin each becomes a Diagnostic (and a log line); scanning goes on. Never throws for a bad
  // library. (A library whose static constructors abort or crash is beyond any in-process
  // loader: it ends the process before the host regains control.)
  void ScanFolders(const std::vector<std::filesystem::path>& folders);
  // Loads one library; returns true when it was accepted as a plugin.
  bool LoadLibrary(const std::filesystem::path& file);

  const std::vector<PluginInfo>& plugins() const { return plugins_; }
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }
  const PluginInfo* Find(const std::string& id) const;

  // Checks options against the plugin's declared table without creating anything: every unknown
  // key, missing required option and bad value, in key order. Throws ccgs::InputError when the
  // id is unknown.
  std::vector<OptionProblem> CheckOptions(const std::string& id, const OptionMap& options) const;

  // Creates a stage object. Throws ccgs::InputError naming the plugin when the id is unknown, the
  // kind is not the one asked for, or an option is bad (CheckOptions); ccgs::Error when the
  // plugin's factory fails (with the factory's message).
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
  const Entry& FindEntry(const std::string& id, const char* kind) const;
  void* CreateRaw(const std::string& id, const char* kind, const OptionMap& options,
                  std::shared_ptr<void>* keep_alive, void (**destroy)(void*)) const;
  template <typename Interface>
  std::shared_ptr<Interface> Create(const std::string& id, const OptionMap& options) const;
  void Note(Diagnostic::Level level, const std::filesystem::path& file, const std::string& message,
            const std::string& plugin_id = "");

  HostRequirements requirements_;
  std::vector<Entry> entries_;
  std::vector<PluginInfo> plugins_;
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace ccgs::plugin
