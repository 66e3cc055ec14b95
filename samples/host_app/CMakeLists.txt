# A minimal host application, a complete project of its own: it needs nothing but an installed ccgs.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/ccgs/install && cmake --build build
#   build/ccgs_sample_host_app /path/to/plugin/folder [SEGMENTER_ID]
# Inside the ccgs tree the same file builds against the targets of the tree itself.
cmake_minimum_required(VERSION 3.16)
project(example_host_app VERSION 1.0.0 LANGUAGES CXX)

if(NOT TARGET ccgs::host)
  find_package(ccgs 0.1 REQUIRED)
endif()

add_executable(ccgs_sample_host_app host_app.cc)
target_link_libraries(ccgs_sample_host_app PRIVATE ccgs::host)
