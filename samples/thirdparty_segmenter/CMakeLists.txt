# A complete out-of-tree ccgs segmenter plugin. It needs nothing but the installed SDK:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/ccgs/install && cmake --build build
#   ccgs plugins --plugin-dir build
cmake_minimum_required(VERSION 3.16)
project(example_threshold_segmenter VERSION 1.0.0 LANGUAGES CXX)

find_package(ccgs_sdk 0.1 REQUIRED)

add_library(example_threshold_segmenter MODULE threshold_segmenter.cc)
target_link_libraries(example_threshold_segmenter PRIVATE ccgs::sdk)
# Export only the plugin entry point.
set_target_properties(example_threshold_segmenter PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                             VISIBILITY_INLINES_HIDDEN ON)
# `cmake --install` puts the plugin where the ccgs of that prefix looks for plugins. An SDK-only
# prefix has no ccgs to look: use `ccgs --plugin-dir <build folder>` or CCGS_PLUGIN_PATH.
if(CCGS_SDK_PLUGIN_DIR)
  install(TARGETS example_threshold_segmenter LIBRARY DESTINATION "${CCGS_SDK_PLUGIN_DIR}")
else()
  message(STATUS "this SDK has no ccgs beside it: load the plugin with ccgs --plugin-dir ${CMAKE_BINARY_DIR}")
endif()
