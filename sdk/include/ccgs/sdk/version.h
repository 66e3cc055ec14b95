// Versions of the plugin contract. The host refuses a plugin whose ABI version differs or whose
// API version is newer than its own (an older API is fine: interfaces are only ever added).
#pragma once

#include <cstdint>

// Bumped on any change that breaks binary compatibility of the SDK types or interfaces.
#define CCGS_SDK_ABI_VERSION 2
// Bumped on additions (new interface versions, new fields at the end of versioned structs).
#define CCGS_SDK_API_VERSION 1

#define CCGS_SDK_STRINGIFY_IMPL(x) #x
#define CCGS_SDK_STRINGIFY(x) CCGS_SDK_STRINGIFY_IMPL(x)

// Compiler id + major version (reported in listings and messages, never compared).
#if defined(__clang__)
#define CCGS_SDK_COMPILER "clang-" CCGS_SDK_STRINGIFY(__clang_major__)
#elif defined(__GNUC__)
#define CCGS_SDK_COMPILER "gcc-" CCGS_SDK_STRINGIFY(__GNUC__)
#elif defined(_MSC_VER)
#define CCGS_SDK_COMPILER "msvc-" CCGS_SDK_STRINGIFY(_MSC_VER)
#else
#define CCGS_SDK_COMPILER "unknown"
#endif

namespace ccgs::sdk {

inline constexpr std::uint32_t kAbiVersion = CCGS_SDK_ABI_VERSION;
inline constexpr std::uint32_t kApiVersion = CCGS_SDK_API_VERSION;
inline constexpr const char* kSdkVersionString = "0.1.0";

}  // namespace ccgs::sdk
