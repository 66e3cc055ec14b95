#include "framework/plugin/plugin_host.h"

#include <algorithm>
#include <boost/dll/shared_library.hpp>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "framework/core/check.h"
#include "framework/core/log.h"

namespace ccgs::plugin {
namespace fs = std::filesystem;

class LoadedLibrary {
 public:
  explicit LoadedLibrary(boost::dll::shared_library library) : library_(std::move(library)) {}
  boost::dll::shared_library& get() { return library_; }

 private:
  boost::dll::shared_library library_;
};

namespace {

const char* const kKinds[] = {"segmenter", "pointmap", "associator", "optimizer"};

bool IsKnownKind(const char* kind) {
  return kind && std::any_of(std::begin(kKinds), std::end(kKinds),
                             [&](const char* k) { return std::strcmp(k, kind) == 0; });
}

std::string Text(const char* s) { return s ? s : ""; }

bool LooksLikeSharedLibrary(const fs::path& file) {
  return file.extension() == boost::dll::shared_library::suffix().string();
}

}  // namespace

PluginHost::PluginHost(HostRequirements requirements) : requirements_(std::move(requirements)) {}
PluginHost::~PluginHost() = default;

std::vector<fs::path> PluginHost::SearchPath(const fs::path& install_dir,
                                             const std::vector<std::string>& extra_dirs) {
  std::vector<fs::path> path;
  if (!install_dir.empty()) path.push_back(install_dir);
  if (const char* env = std::getenv("CCGS_PLUGIN_PATH")) {
    std::stringstream stream(env);
    std::string folder;
    while (std::getline(stream, folder, ':')) {
      if (!folder.empty()) path.emplace_back(folder);
    }
  }
  for (const auto& dir : extra_dirs) path.emplace_back(dir);
  return path;
}

void PluginHost::Note(Diagnostic::Level level, const fs::path& file, const std::string& message) {
  diagnostics_.push_back({level, file, message});
  if (level == Diagnostic::Level::kRefused) {
    core::Log(core::LogLevel::kError, message);
  } else {
    core::Log(core::LogLevel::kWarning, message);
  }
}

void PluginHost::ScanFolders(const std::vector<fs::path>& folders) {
  for (const auto& folder : folders) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) {
      Note(Diagnostic::Level::kSkipped, folder, folder.string() + ": plugin folder does not exist, skipped");
      continue;
    }
    std::vector<fs::path> files;
    for (const auto& item : fs::directory_iterator(folder, ec)) {
      if (item.is_regular_file() && LooksLikeSharedLibrary(item.path())) files.push_back(item.path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& file : files) LoadLibrary(file);
  }
}

bool PluginHost::LoadLibrary(const fs::path& file) {
  const std::string name = file.string();
  boost::dll::shared_library library;
  try {
    library.load(boost::dll::fs::path(name), boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    Note(Diagnostic::Level::kSkipped, file, name + ": not a loadable library, skipped (" + e.what() + ")");
    return false;
  }
  if (!library.has(CCGS_PLUGIN_ENTRY_POINT_NAME)) {
    Note(Diagnostic::Level::kSkipped, file,
         name + ": no " CCGS_PLUGIN_ENTRY_POINT_NAME " entry point, not a ccgs plugin, skipped");
    return false;
  }
  const CcgsPluginDescriptor* descriptor = nullptr;
  try {
    descriptor = library.get<const CcgsPluginDescriptor*()>(CCGS_PLUGIN_ENTRY_POINT_NAME)();
  } catch (const std::exception& e) {
    Note(Diagnostic::Level::kRefused, file, name + ": entry point failed: " + e.what());
    return false;
  }
  if (!descriptor || descriptor->struct_size < sizeof(CcgsPluginDescriptor)) {
    Note(Diagnostic::Level::kRefused, file, name + ": refused: descriptor missing or too small");
    return false;
  }
  const std::string id = Text(descriptor->id);
  const std::string label = name + " (" + (id.empty() ? "no id" : id) + "): refused: ";
  // Refuse before creating anything: the descriptor's C fields are all we have read.
  if (descriptor->abi_version != requirements_.abi_version) {
    Note(Diagnostic::Level::kRefused, file,
         label + "built for ABI version " + std::to_string(descriptor->abi_version) +
             ", this host needs ABI version " + std::to_string(requirements_.abi_version));
    return false;
  }
  if (Text(descriptor->toolchain) != requirements_.toolchain) {
    Note(Diagnostic::Level::kRefused, file,
         label + "built with toolchain " + Text(descriptor->toolchain) + ", this host needs " +
             requirements_.toolchain);
    return false;
  }
  if (descriptor->api_version > requirements_.api_version) {
    Note(Diagnostic::Level::kRefused, file,
         label + "built against API version " + std::to_string(descriptor->api_version) +
             ", this host supports up to API version " + std::to_string(requirements_.api_version));
    return false;
  }
  if (!IsKnownKind(descriptor->kind) || id.empty() || !descriptor->create || !descriptor->destroy) {
    Note(Diagnostic::Level::kRefused, file,
         label + "descriptor incomplete (kind '" + Text(descriptor->kind) + "', id, create and destroy are required)");
    return false;
  }
  if (const PluginInfo* existing = Find(id)) {
    Note(Diagnostic::Level::kSkipped, file,
         name + ": plugin id " + id + " is already provided by " + existing->file.string() + ", skipped");
    return false;
  }
  Entry entry;
  entry.info = PluginInfo{id,
                          Text(descriptor->kind),
                          Text(descriptor->version),
                          Text(descriptor->description),
                          Text(descriptor->options_help),
                          Text(descriptor->toolchain),
                          descriptor->abi_version,
                          descriptor->api_version,
                          file};
  entry.descriptor = descriptor;
  entry.library = std::make_shared<LoadedLibrary>(std::move(library));
  plugins_.push_back(entry.info);
  entries_.push_back(std::move(entry));
  return true;
}

const PluginInfo* PluginHost::Find(const std::string& id) const {
  for (const auto& info : plugins_) {
    if (info.id == id) return &info;
  }
  return nullptr;
}

void* PluginHost::CreateRaw(const std::string& id, const char* kind, const OptionMap& options,
                            std::shared_ptr<void>* keep_alive, void (**destroy)(void*)) const {
  const Entry* entry = nullptr;
  for (const auto& e : entries_) {
    if (e.info.id == id) entry = &e;
  }
  if (!entry) {
    std::string known;
    for (const auto& e : entries_) {
      if (e.info.kind == kind) known += (known.empty() ? "" : ", ") + e.info.id;
    }
    CCGS_CHECK_INPUT(false, "no " << kind << " plugin with id '" << id << "' was found (available: "
                                  << (known.empty() ? "none" : known) << ")");
  }
  CCGS_CHECK_INPUT(entry->info.kind == kind, "plugin '" << id << "' is a " << entry->info.kind
                                                        << ", not a " << kind);
  std::vector<const char*> keys, values;
  for (const auto& [key, value] : options) {
    keys.push_back(key.c_str());
    values.push_back(value.c_str());
  }
  char error[2048] = {0};
  void* object = nullptr;
  try {
    object = entry->descriptor->create(keys.data(), values.data(), keys.size(), error, sizeof error);
  } catch (...) {  // a plugin not built with the SDK macro may still throw
    CCGS_THROW("plugin '" << id << "' (" << entry->info.file.string() << "): factory threw an exception");
  }
  CCGS_CHECK(object, "plugin '" << id << "' (" << entry->info.file.string() << "): cannot create: "
                                << (error[0] ? error : "factory returned nothing"));
  *keep_alive = entry->library;
  *destroy = entry->descriptor->destroy;
  return object;
}

template <typename Interface>
std::shared_ptr<Interface> PluginHost::Create(const std::string& id, const OptionMap& options) const {
  std::shared_ptr<void> library;
  void (*destroy)(void*) = nullptr;
  void* raw = CreateRaw(id, sdk::StageKind<Interface>::kName, options, &library, &destroy);
  // The deleter owns a reference to the library, so the code outlives every object it made.
  return std::shared_ptr<Interface>(static_cast<Interface*>(raw),
                                    [library, destroy](Interface* object) { destroy(object); });
}

std::shared_ptr<sdk::Segmenter> PluginHost::CreateSegmenter(const std::string& id, const OptionMap& options) const {
  return Create<sdk::Segmenter>(id, options);
}
std::shared_ptr<sdk::PointmapProvider> PluginHost::CreatePointmapProvider(const std::string& id,
                                                                          const OptionMap& options) const {
  return Create<sdk::PointmapProvider>(id, options);
}
std::shared_ptr<sdk::Associator> PluginHost::CreateAssociator(const std::string& id, const OptionMap& options) const {
  return Create<sdk::Associator>(id, options);
}
std::shared_ptr<sdk::GaussianOptimizer> PluginHost::CreateOptimizer(const std::string& id,
                                                                    const OptionMap& options) const {
  return Create<sdk::GaussianOptimizer>(id, options);
}

}  // namespace ccgs::plugin
