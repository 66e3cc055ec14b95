#include "framework/plugin/plugin_host.h"

#include <algorithm>
#include <boost/dll/shared_library.hpp>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "framework/core/check.h"
#include "framework/core/spelling.h"
#include "framework/core/log.h"
#include "framework/plugin/elf_check.h"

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

// The facts compared, in the order a refusal names the first that differs: what decides name
// mangling and the standard library first, then layout modes, then the sizes they imply.
struct FactRow {
  const char* what;
  std::string AbiFacts::*text;
  std::uint32_t AbiFacts::*number;
};
const FactRow kFactRows[] = {
    {"C++ ABI", &AbiFacts::cxx_abi, nullptr},
    {"standard library", &AbiFacts::stdlib, nullptr},
    {"standard library ABI", &AbiFacts::stdlib_abi, nullptr},
    {"container mode", &AbiFacts::container_mode, nullptr},
    {"sizeof(std::string)", nullptr, &AbiFacts::size_string},
    {"alignof(std::string)", nullptr, &AbiFacts::align_string},
    {"sizeof(std::vector)", nullptr, &AbiFacts::size_vector},
    {"alignof(std::vector)", nullptr, &AbiFacts::align_vector},
    {"sizeof(std::function)", nullptr, &AbiFacts::size_function},
    {"alignof(std::function)", nullptr, &AbiFacts::align_function},
    {"sizeof(std::span)", nullptr, &AbiFacts::size_span},
    {"alignof(std::span)", nullptr, &AbiFacts::align_span},
};

}  // namespace

AbiFacts AbiFacts::FromC(const CcgsAbiFacts& c) {
  return AbiFacts{Text(c.cxx_abi),   Text(c.stdlib),  Text(c.stdlib_abi),  Text(c.container_mode),
                  c.size_string,     c.align_string,  c.size_vector,       c.align_vector,
                  c.size_function,   c.align_function, c.size_span,        c.align_span,
                  Text(c.compiler)};
}

AbiFacts AbiFacts::ThisLibrary() {
  static const CcgsAbiFacts facts = CCGS_SDK_ABI_FACTS;  // expanded here, in the host library's build
  return FromC(facts);
}

std::string AbiFacts::Difference(const AbiFacts& plugin) const {
  for (const FactRow& row : kFactRows) {
    if (row.text && plugin.*row.text != this->*row.text) {
      std::string text = "built with " + std::string(row.what) + " " + plugin.*row.text + ", this host with " +
                         this->*row.text;
      // Name the layout consequence where the mode changes a container the SDK passes.
      if (row.text == &AbiFacts::container_mode && plugin.size_vector != size_vector) {
        text += " (std::vector is " + std::to_string(plugin.size_vector) + " bytes there, " +
                std::to_string(size_vector) + " here)";
      }
      return text;
    }
    if (row.number && plugin.*row.number != this->*row.number) {
      return "built with " + std::string(row.what) + " = " + std::to_string(plugin.*row.number) + ", this host with " +
             std::to_string(this->*row.number);
    }
  }
  return {};
}

std::string AbiFacts::Summary() const {
  std::string text = stdlib + "/" + stdlib_abi + ", " + cxx_abi;
  if (container_mode != "none") text += ", " + container_mode;
  return text;
}

HostRequirements HostRequirements::ThisLibrary() {
  return HostRequirements{sdk::kAbiVersion, sdk::kApiVersion, AbiFacts::ThisLibrary()};
}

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

void PluginHost::Note(Diagnostic::Level level, const fs::path& file, const std::string& message,
                      const std::string& plugin_id) {
  diagnostics_.push_back({level, file, message, plugin_id});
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
    fs::directory_iterator it(folder, ec);
    for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
      const fs::path path = it->path();
      if (!LooksLikeSharedLibrary(path)) continue;
      // status() follows links: a loop or a dangling link is one bad entry, not a failed scan.
      std::error_code status_ec;
      const fs::file_status status = fs::status(path, status_ec);
      if (status_ec) {
        Note(Diagnostic::Level::kSkipped, path, path.string() + ": cannot be read, skipped (" + status_ec.message() + ")");
        continue;
      }
      if (fs::is_regular_file(status)) files.push_back(path);
    }
    if (ec) {
      Note(Diagnostic::Level::kSkipped, folder,
           folder.string() + ": cannot list the plugin folder, skipped (" + ec.message() + ")");
    }
    std::sort(files.begin(), files.end());
    for (const auto& file : files) LoadLibrary(file);
  }
}

bool PluginHost::LoadLibrary(const fs::path& file) {
  const std::string name = file.string();
  if (const std::string problem = ElfProblem(file); !problem.empty()) {
    Note(Diagnostic::Level::kSkipped, file, name + ": not a loadable library, skipped (" + problem + ")");
    return false;
  }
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
  if (!descriptor) {
    Note(Diagnostic::Level::kRefused, file, name + ": refused: the entry point returned no descriptor");
    return false;
  }
  // The first three fields are the same in every ABI version; read nothing else before they match.
  const std::string version_label = name + ": refused: ";
  if (descriptor->abi_version != requirements_.abi_version) {
    Note(Diagnostic::Level::kRefused, file,
         version_label + "built for ABI version " + std::to_string(descriptor->abi_version) +
             ", this host needs ABI version " + std::to_string(requirements_.abi_version));
    return false;
  }
  if (descriptor->struct_size < sizeof(CcgsPluginDescriptor) || !descriptor->abi ||
      descriptor->abi->struct_size < sizeof(CcgsAbiFacts)) {
    Note(Diagnostic::Level::kRefused, file, version_label + "descriptor or ABI facts missing or too small");
    return false;
  }
  const std::string id = Text(descriptor->id);
  const std::string label = name + " (" + (id.empty() ? "no id" : id) + "): refused: ";
  // Refuse before creating anything: the descriptor's C fields are all we have read.
  const AbiFacts facts = AbiFacts::FromC(*descriptor->abi);
  if (const std::string difference = requirements_.abi.Difference(facts); !difference.empty()) {
    Note(Diagnostic::Level::kRefused, file, label + difference, id);
    return false;
  }
  if (descriptor->api_version > requirements_.api_version) {
    Note(Diagnostic::Level::kRefused, file,
         label + "built against API version " + std::to_string(descriptor->api_version) +
             ", this host supports up to API version " + std::to_string(requirements_.api_version),
         id);
    return false;
  }
  if (!IsKnownKind(descriptor->kind) || id.empty() || !descriptor->create || !descriptor->destroy ||
      (descriptor->option_count > 0 && !descriptor->options)) {
    Note(Diagnostic::Level::kRefused, file,
         label + "descriptor incomplete (kind '" + Text(descriptor->kind) +
             "', id, create, destroy and the option table are required)",
         id);
    return false;
  }
  if (const PluginInfo* existing = Find(id)) {
    Note(Diagnostic::Level::kSkipped, file,
         name + ": plugin id " + id + " is already provided by " + existing->file.string() + ", skipped");
    return false;
  }
  Entry entry;
  entry.info.id = id;
  entry.info.kind = Text(descriptor->kind);
  entry.info.version = Text(descriptor->version);
  entry.info.description = Text(descriptor->description);
  for (std::size_t i = 0; i < descriptor->option_count; ++i) entry.info.options.push_back(sdk::SpecFromC(descriptor->options[i]));
  entry.info.abi = facts;
  entry.info.abi_version = descriptor->abi_version;
  entry.info.api_version = descriptor->api_version;
  entry.info.file = file;
  entry.descriptor = descriptor;
  entry.library = std::make_shared<LoadedLibrary>(std::move(library));
  plugins_.push_back(entry.info);
  entries_.push_back(std::move(entry));
  // Loaded with RTLD_LOCAL, but a plugin's exported symbols still lose to a copy the host loaded
  // first: its calls into a static library it exports go to the host's version of that library.
  if (const std::vector<std::string> foreign = ForeignExports(file); !foreign.empty()) {
    std::string examples;
    for (std::size_t i = 0; i < foreign.size() && i < 3; ++i) examples += (i ? ", " : "") + foreign[i];
    Note(Diagnostic::Level::kWarning, file,
         name + " (" + id + "): exports " + std::to_string(foreign.size()) + " symbol" +
             (foreign.size() == 1 ? "" : "s") + " outside the SDK (" + examples + (foreign.size() > 3 ? ", ..." : "") +
             "): a library linked in statically without -Wl,--exclude-libs,ALL, whose calls the host's own copy "
             "may take over; build the plugin with ccgs_add_plugin()",
         id);
  }
  return true;
}

const PluginInfo* PluginHost::Find(const std::string& id) const {
  for (const auto& info : plugins_) {
    if (info.id == id) return &info;
  }
  return nullptr;
}

const PluginHost::Entry& PluginHost::FindEntry(const std::string& id, const char* kind) const {
  for (const auto& e : entries_) {
    if (e.info.id == id) {
      CCGS_CHECK_INPUT(!kind || e.info.kind == kind, "plugin '" << id << "' is a " << e.info.kind << ", not a " << kind);
      return e;
    }
  }
  std::string known;
  for (const auto& e : entries_) {
    if (!kind || e.info.kind == kind) known += (known.empty() ? "" : ", ") + e.info.id;
  }
  throw InputError("no " + std::string(kind ? kind : "") + (kind ? " " : "") + "plugin with id '" + id +
                   "' was found (available: " + (known.empty() ? "none" : known) + ")");
}

std::vector<OptionProblem> PluginHost::CheckOptions(const std::string& id, const OptionMap& options) const {
  const PluginInfo& info = FindEntry(id, nullptr).info;
  std::vector<OptionProblem> problems;
  std::string known;
  std::vector<std::string> keys;
  for (const auto& spec : info.options) {
    known += (known.empty() ? "" : ", ") + spec.key;
    keys.push_back(spec.key);
  }
  for (const auto& [key, value] : options) {
    // A structured binding cannot be captured by clang 14 (the fuzzing build's compiler).
    const std::string& name = key;
    const auto spec = std::find_if(info.options.begin(), info.options.end(),
                                   [&](const sdk::OptionSpec& s) { return s.key == name; });
    if (spec == info.options.end()) {
      problems.push_back({key, "is not an option of " + id + " (its options: " + (known.empty() ? "none" : known) + ")" +
                                   core::DidYouMean(key, keys)});
    } else if (const std::string problem = spec->Problem(value.values, value.is_list); !problem.empty()) {
      problems.push_back({key, problem});
    }
  }
  for (const auto& spec : info.options) {
    if (spec.required && !options.count(spec.key)) problems.push_back({spec.key, "is required: " + spec.help});
  }
  return problems;
}

void* PluginHost::CreateRaw(const std::string& id, const char* kind, const OptionMap& options,
                            std::shared_ptr<void>* keep_alive, void (**destroy)(void*)) const {
  const Entry& entry = FindEntry(id, kind);
  const std::vector<OptionProblem> problems = CheckOptions(id, options);
  CCGS_CHECK_INPUT(problems.empty(), "plugin '" << id << "': option '" << problems.front().key << "' "
                                                << problems.front().message);
  std::vector<const char*> keys, values;
  for (const auto& [key, value] : options) {
    for (const auto& element : value.values) {
      keys.push_back(key.c_str());
      values.push_back(element.c_str());
    }
  }
  char error[2048] = {0};
  void* object = nullptr;
  try {
    object = entry.descriptor->create(keys.data(), values.data(), keys.size(), error, sizeof error);
  } catch (...) {  // a plugin not built with the SDK macro may still throw
    CCGS_THROW("plugin '" << id << "' (" << entry.info.file.string() << "): factory threw an exception");
  }
  CCGS_CHECK(object, "plugin '" << id << "' (" << entry.info.file.string() << "): cannot create: "
                                << (error[0] ? error : "factory returned nothing"));
  *keep_alive = entry.library;
  *destroy = entry.descriptor->destroy;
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
