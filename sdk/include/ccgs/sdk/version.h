// Versions of the plugin contract and the toolchain tag that a plugin and the host must agree on.
// The host refuses a plugin whose ABI version or toolchain differs, or whose API version is newer.
#pragma once

#include <cstdint>

// Bumped on any change that breaks binary compatibility of the SDK types or interfaces.
#define CCGS_SDK_ABI_VERSION 1
// Bumped on additions (new interface versions, new fields at the end of versioned structs).
#define CCGS_SDK_API_VERSION 1

#define CCGS_SDK_STRINGIFY_IMPL(x) #x
#define CCGS_SDK_STRINGIFY(x) CCGS_SDK_STRINGIFY_IMPL(x)

// Compiler id + major version.
#if defined(__clang__)
#define CCGS_SDK_COMPILER "clang-" CCGS_SDK_STRINGIFY(__clang_major__)
#elif defined(__GNUC__)
#define CCGS_SDK_COMPILER "gcc-" CCGS_SDK_STRINGIFY(__GNUC__)
#elif defined(_MSC_VER)
#define CCGS_SDK_COMPILER "msvc-" CCGS_SDK_STRINGIFY(_MSC_VER)
#else
#define CCGS_SDK_COMPILER "unknown"
#endif

// Standard library (and, for libstdc++, which std::string ABI it uses: the SDK passes std types).
#include <version>
#if defined(_LIBCPP_VERSION)
#define CCGS_SDK_STDLIB "libc++"
#elif defined(__GLIBCXX__)
#if defined(_GLIBCXX_USE_CXX11_ABI) && _GLIBCXX_USE_CXX11_ABI
#define CCGS_SDK_STDLIB "libstdc++-cxx11"
#else
#define CCGS_SDK_STDLIB "libstdc++-old"
#endif
#elif defined(_MSVC_STL_VERSION)
#define CCGS_SDK_STDLIB "msvcstl"
#else
#define CCGS_SDK_STDLIB "unknown"
#endif

// For example "gcc-12/libstdc++-cxx11".
#define CCGS_SDK_TOOLCHAIN CCGS_SDK_COMPILER "/" CCGS_SDK_STDLIB

namespace ccgs::sdk {

inline constexpr std::uint32_t kAbiVersion = CCGS_SDK_ABI_VERSION;
inline constexpr std::uint32_t kApiVersion = CCGS_SDK_API_VERSION;
inline constexpr const char* kToolchain = CCGS_SDK_TOOLCHAIN;
inline constexpr const char* kSdkVersionString = "0.1.0";

}  // namespace ccgs::sdk
