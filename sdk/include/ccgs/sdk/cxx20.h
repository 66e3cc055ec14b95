// Every SDK header that needs C++20 includes this one first, so a pre-C++20 build stops with a
// plain message instead of an error deep inside std::span. (types.h and status.h are C++17-clean:
// CUDA sources of the framework include them.)
#pragma once

#if (defined(_MSVC_LANG) ? _MSVC_LANG : __cplusplus) < 202002L
#error "the ccgs SDK needs C++20 (it passes std::span): compile with -std=c++20 (CMake: target_link_libraries(... ccgs::sdk) sets it, or CMAKE_CXX_STANDARD 20)"
#endif
