// The plugin handshake: a C descriptor every plugin library exports through one entry point, and the
// macro that writes it. The host reads the descriptor (versions, ABI facts, kind, id, option
// table) before it creates anything; no exception ever crosses this boundary.
#pragma once

#include "ccgs/sdk/cxx20.h"  // first: it stops a pre-C++20 build with a plain message

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "ccgs/sdk/abi.h"
#include "ccgs/sdk/associator.h"
#include "ccgs/sdk/gaussian_optimizer.h"
#include "ccgs/sdk/options.h"
#include "ccgs/sdk/pointmap_provider.h"
#include "ccgs/sdk/segmenter.h"
#include "ccgs/sdk/version.h"

#if defined(_WIN32)
#define CCGS_PLUGIN_EXPORT __declspec(dllexport)
#else
#define CCGS_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

// Name of the one symbol every plugin library exports.
#define CCGS_PLUGIN_ENTRY_POINT ccgs_plugin_descriptor
#define CCGS_PLUGIN_ENTRY_POINT_NAME "ccgs_plugin_descriptor"

extern "C" {

// Versioned by struct_size: fields are only ever added at the end. The host reads abi_version and
// struct_size first, then the ABI facts, and refuses a mismatch before it calls anything else.
struct CcgsPluginDescriptor {
  std::uint32_t struct_size;
  std::uint32_t abi_version;
  std::uint32_t api_version;
  const CcgsAbiFacts* abi;  // layout facts of the plugin's build (CCGS_SDK_ABI_FACTS)
  const char* kind;         // "segmenter" | "pointmap" | "associator" | "optimizer"
  const char* id;           // reverse-DNS, e.g. "org.example.segmenter.mymodel"
  const char* version;      // the plugin's own version, e.g. "1.2.0"
  const char* description;  // one line for humans
  const CcgsOptionSpec* options;  // the plugin's option table (OptionSchema::c_specs())
  std::size_t option_count;
  // Creates the stage object from `count` key/value option strings (a list option's key once per
  // element). Returns a pointer to the object's interface type (Segmenter*, PointmapProvider*, …
  // as `kind` says) or null after writing a NUL-terminated message of at most error_size bytes
  // into `error`.
  void* (*create)(const char* const* keys, const char* const* values, std::size_t count, char* error,
                  std::size_t error_size);
  // Destroys an object made by `create`, inside the plugin that made it.
  void (*destroy)(void* object);
};

typedef const CcgsPluginDescriptor* (*CcgsPluginEntryPointFn)(void);
}

namespace ccgs::sdk {

template <typename Interface>
struct StageKind;
template <>
struct StageKind<Segmenter> {
  static constexpr const char* kName = "segmenter";
};
template <>
struct StageKind<PointmapProvider> {
  static constexpr const char* kName = "pointmap";
};
template <>
struct StageKind<Associator> {
  static constexpr const char* kName = "associator";
};
template <>
struct StageKind<GaussianOptimizer> {
  static constexpr const char* kName = "optimizer";
};

// Runs `body` and turns any exception into an error Status, so interface calls never throw.
template <typename Body>
Status Guard(Body&& body) noexcept {
  try {
    return body();
  } catch (const std::exception& e) {
    return Status::Error(e.what());
  } catch (...) {
    return Status::Error("unknown exception");
  }
}

namespace detail {

inline void CopyMessage(const char* message, char* error, std::size_t error_size) {
  if (!error || error_size == 0) return;
  std::strncpy(error, message, error_size - 1);
  error[error_size - 1] = '\0';
}

// Parses the options with the plugin's schema and constructs Class from the result.
template <typename Interface, typename Class, auto Schema>
void* CreateStage(const char* const* keys, const char* const* values, std::size_t count, char* error,
                  std::size_t error_size) noexcept {
  try {
    std::vector<std::pair<std::string, std::string>> pairs;
    for (std::size_t i = 0; i < count; ++i) pairs.emplace_back(keys[i], values[i]);
    Interface* object = new Class(Schema().Parse(pairs));
    return static_cast<void*>(object);
  } catch (const std::exception& e) {
    CopyMessage(e.what(), error, error_size);
  } catch (...) {
    CopyMessage("unknown exception", error, error_size);
  }
  return nullptr;
}

template <typename Interface>
void DestroyStage(void* object) noexcept {
  delete static_cast<Interface*>(object);
}

}  // namespace detail

template <typename Interface, typename Class, auto Schema>
CcgsPluginDescriptor MakeDescriptor(const CcgsAbiFacts* abi, const char* id, const char* version,
                                    const char* description) {
  static_assert(std::is_base_of_v<Interface, Class>, "the plugin class must derive from the stage interface");
  using Options = typename std::remove_cvref_t<decltype(Schema())>::Options;
  static_assert(std::is_constructible_v<Class, const Options&>,
                "the plugin class needs a constructor taking the schema's options struct");
  const auto specs = Schema().c_specs();
  return CcgsPluginDescriptor{sizeof(CcgsPluginDescriptor),
                              kAbiVersion,
                              kApiVersion,
                              abi,
                              StageKind<Interface>::kName,
                              id,
                              version,
                              description,
                              specs.data(),
                              specs.size(),
                              &detail::CreateStage<Interface, Class, Schema>,
                              &detail::DestroyStage<Interface>};
}

}  // namespace ccgs::sdk

// Writes the plugin's entry point. `schema` names a function returning the plugin's
// `const ccgs::sdk::OptionSchema<Options>&` (ccgs::sdk::NoOptionSchema for none); Class derives
// from Interface and has a constructor taking `const Options&`, which may throw (the message
// becomes the factory's error). The ABI facts are expanded here, in the plugin's own build.
//   CCGS_PLUGIN(ccgs::sdk::Segmenter, MySegmenter, "org.example.segmenter.mine", "1.0.0",
//               "What it does", MySchema)
#define CCGS_PLUGIN(Interface, Class, id, version, description, schema)                              \
  extern "C" CCGS_PLUGIN_EXPORT const CcgsPluginDescriptor* CCGS_PLUGIN_ENTRY_POINT() {              \
    static const CcgsAbiFacts abi_facts = CCGS_SDK_ABI_FACTS;                                       \
    static const CcgsPluginDescriptor descriptor =                                                  \
        ::ccgs::sdk::MakeDescriptor<Interface, Class, &schema>(&abi_facts, id, version, description); \
    return &descriptor;                                                                             \
  }
