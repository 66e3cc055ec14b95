// The plugin handshake: a C descriptor every plugin library exports through one entry point, and the
// macro that writes it. The host reads the descriptor (versions, toolchain, kind, id) before it
// creates anything; no exception ever crosses this boundary.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <map>
#include <string>
#include <utility>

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

// Versioned by struct_size: fields are only ever added at the end.
struct CcgsPluginDescriptor {
  std::uint32_t struct_size;
  std::uint32_t abi_version;
  std::uint32_t api_version;
  const char* toolchain;    // CCGS_SDK_TOOLCHAIN of the plugin's build
  const char* kind;         // "segmenter" | "pointmap" | "associator" | "optimizer"
  const char* id;           // reverse-DNS, e.g. "org.example.segmenter.mymodel"
  const char* version;      // the plugin's own version, e.g. "1.2.0"
  const char* description;  // one line for humans
  const char* options_help; // "key=default: meaning" lines, may be empty
  // Creates the stage object from `count` key/value option strings. Returns a pointer to the object's
  // interface type (Segmenter*, PointmapProvider*, … as `kind` says) or null after writing a
  // NUL-terminated message of at most error_size bytes into `error`.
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

// Constructs Class from the options, then rejects any option the constructor did not read.
template <typename Interface, typename Class>
void* CreateStage(const char* const* keys, const char* const* values, std::size_t count, char* error,
                  std::size_t error_size) noexcept {
  try {
    std::map<std::string, std::string> map;
    for (std::size_t i = 0; i < count; ++i) map[keys[i]] = values[i];
    PluginOptions options(std::move(map));
    Interface* object = new Class(options);
    try {
      options.CheckAllUsed();
    } catch (...) {
      delete object;
      throw;
    }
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

template <typename Interface, typename Class>
CcgsPluginDescriptor MakeDescriptor(const char* id, const char* version, const char* description,
                                    const char* options_help) {
  return CcgsPluginDescriptor{sizeof(CcgsPluginDescriptor),
                              kAbiVersion,
                              kApiVersion,
                              kToolchain,
                              StageKind<Interface>::kName,
                              id,
                              version,
                              description,
                              options_help,
                              &detail::CreateStage<Interface, Class>,
                              &detail::DestroyStage<Interface>};
}

}  // namespace ccgs::sdk

// Writes the plugin's entry point. Class must derive from Interface and have a constructor taking
// `ccgs::sdk::PluginOptions&`; it may throw (the message becomes the factory's error).
//   CCGS_PLUGIN(ccgs::sdk::Segmenter, MySegmenter, "org.example.segmenter.mine", "1.0.0",
//               "What it does", "threshold=0.5: mask score cut-off")
#define CCGS_PLUGIN(Interface, Class, id, version, description, options_help)                    \
  extern "C" CCGS_PLUGIN_EXPORT const CcgsPluginDescriptor* CCGS_PLUGIN_ENTRY_POINT() {          \
    static const CcgsPluginDescriptor descriptor =                                              \
        ::ccgs::sdk::MakeDescriptor<Interface, Class>(id, version, description, options_help);  \
    return &descriptor;                                                                         \
  }
