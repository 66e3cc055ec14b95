// The facts that decide whether a plugin and a host can share the SDK's C++ types: the C++ ABI
// family, the standard library and its ABI flavour (libstdc++'s dual string ABI, libc++'s ABI
// namespace), library modes that change container layout (_GLIBCXX_DEBUG), and the size and
// alignment of the std types the SDK passes. The compiler's name and version are carried for
// messages only: a clang plugin against a gcc host is fine when these facts agree.
#pragma once

#include "ccgs/sdk/cxx20.h"  // first: it stops a pre-C++20 build with a plain message

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>
#include <version>

#include "ccgs/sdk/version.h"

#if defined(_MSC_VER) && !defined(__clang__)
#define CCGS_SDK_CXX_ABI "msvc"
#elif defined(__GXX_ABI_VERSION)
#define CCGS_SDK_CXX_ABI "itanium"
#else
#define CCGS_SDK_CXX_ABI "unknown"
#endif

#if defined(_LIBCPP_VERSION)
#define CCGS_SDK_STDLIB_NAME "libc++"
#define CCGS_SDK_STDLIB_ABI CCGS_SDK_STRINGIFY(_LIBCPP_ABI_NAMESPACE)
#elif defined(__GLIBCXX__)
#define CCGS_SDK_STDLIB_NAME "libstdc++"
#if defined(_GLIBCXX_USE_CXX11_ABI) && _GLIBCXX_USE_CXX11_ABI
#define CCGS_SDK_STDLIB_ABI "cxx11"
#else
#define CCGS_SDK_STDLIB_ABI "pre-cxx11"
#endif
#elif defined(_MSVC_STL_VERSION)
#define CCGS_SDK_STDLIB_NAME "msvcstl"
#define CCGS_SDK_STDLIB_ABI "msvc"
#else
#define CCGS_SDK_STDLIB_NAME "unknown"
#define CCGS_SDK_STDLIB_ABI "unknown"
#endif

// Library modes that swap the containers for differently laid-out ones. (_GLIBCXX_ASSERTIONS
// and libc++'s hardening modes only add checks; they keep the layout and do not count.)
#if defined(_GLIBCXX_DEBUG)
#define CCGS_SDK_CONTAINER_MODE "_GLIBCXX_DEBUG"
#elif defined(_LIBCPP_ABI_BOUNDED_ITERATORS) || defined(_LIBCPP_ABI_BOUNDED_ITERATORS_IN_VECTOR)
#define CCGS_SDK_CONTAINER_MODE "_LIBCPP_ABI_BOUNDED_ITERATORS"
#else
#define CCGS_SDK_CONTAINER_MODE "none"
#endif

extern "C" {

// Versioned by struct_size: fields are only ever added at the end.
struct CcgsAbiFacts {
  std::uint32_t struct_size;
  const char* cxx_abi;         // "itanium" | "msvc"
  const char* stdlib;          // "libstdc++" | "libc++" | "msvcstl"
  const char* stdlib_abi;      // libstdc++: "cxx11" | "pre-cxx11"; libc++: its ABI namespace ("__1")
  const char* container_mode;  // "none" | "_GLIBCXX_DEBUG" | …
  // sizeof and alignof of std::string, std::vector<float>, std::function<bool()>, std::span<const float>.
  std::uint32_t size_string, align_string;
  std::uint32_t size_vector, align_vector;
  std::uint32_t size_function, align_function;
  std::uint32_t size_span, align_span;
  const char* compiler;  // e.g. "gcc-12", "clang-14": reported, never compared
};
}

// The facts of the translation unit that expands it: a plugin's entry point records the plugin's,
// the host library records its own (never the host application's).
#define CCGS_SDK_ABI_FACTS                                                                                 \
  CcgsAbiFacts {                                                                                          \
    sizeof(CcgsAbiFacts), CCGS_SDK_CXX_ABI, CCGS_SDK_STDLIB_NAME, CCGS_SDK_STDLIB_ABI,                    \
        CCGS_SDK_CONTAINER_MODE, sizeof(std::string), alignof(std::string), sizeof(std::vector<float>),   \
        alignof(std::vector<float>), sizeof(std::function<bool()>), alignof(std::function<bool()>),       \
        sizeof(std::span<const float>), alignof(std::span<const float>), CCGS_SDK_COMPILER                \
  }
