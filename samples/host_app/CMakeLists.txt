# A full-pipeline host application, a complete project of its own: it needs nothing but an
# installed ccgs.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/ccgs/install && cmake --build build
#   build/ccgs_sample_host_app OUT_DIR [key=value optimiser options ...]
# Inside the ccgs tree the same file builds against the targets of the tree itself.
cmake_minimum_required(VERSION 3.16)
project(example_host_app VERSION 1.0.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

if(NOT TARGET ccgs::run)
  find_package(ccgs 0.1 REQUIRED)
endif()

add_executable(ccgs_sample_host_app host_app.cc)
target_link_libraries(ccgs_sample_host_app PRIVATE ccgs::run ccgs::host)
