# A complete out-of-tree ccgs segmenter plugin. It needs nothing but the installed SDK:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/ccgs/install && cmake --build build
#   ccgs plugins --plugin-dir build
cmake_minimum_required(VERSION 3.16)
project(example_threshold_segmenter VERSION 1.0.0 LANGUAGES CXX)

find_package(ccgs_sdk 0.1 REQUIRED)

# C++20, hidden symbols but the entry point, its static libraries kept to itself
# (-Wl,--exclude-libs,ALL), and installed where the ccgs of the SDK's prefix looks for plugins
# (an SDK-only prefix has no ccgs to look: use `ccgs --plugin-dir <build folder>` or CCGS_PLUGIN_PATH).
ccgs_add_plugin(example_threshold_segmenter INSTALL SOURCES threshold_segmenter.cc)
