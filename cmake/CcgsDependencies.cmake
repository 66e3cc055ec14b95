# Finds every third-party dependency in one place. The compute core (SDK, core, render, eval's
# metrics and the optimiser's training loop) needs only headers (Eigen, nanoflann, nlohmann-json)
# and, for tests, GoogleTest; everything else is looked up for the full build alone.

# CUDA: AUTO enables it when a CUDA compiler is found.
set(CCGS_HAVE_CUDA OFF)
if(NOT CCGS_WITH_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  if(NOT CMAKE_CUDA_COMPILER AND NOT DEFINED ENV{CUDACXX} AND EXISTS "/usr/local/cuda/bin/nvcc")
    set(CMAKE_CUDA_COMPILER "/usr/local/cuda/bin/nvcc")
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)  # H100 / H200
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(CMAKE_CUDA_STANDARD 17)  # CMake 3.25 cannot pass a C++20 dialect to nvcc 13; kernels need C++17
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    set(CCGS_HAVE_CUDA ON)
  elseif(CCGS_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "CCGS_WITH_CUDA=ON but no CUDA compiler was found (set CMAKE_CUDA_COMPILER)")
  endif()
endif()

set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)

# Eigen: the installed package, or a header folder given by CCGS_EIGEN_INCLUDE_DIR.
set(CCGS_EIGEN_INCLUDE_DIR "" CACHE PATH "Folder holding Eigen/ (when no Eigen3 CMake package is installed)")
if(CCGS_EIGEN_INCLUDE_DIR)
  add_library(ccgs_eigen INTERFACE)
  target_include_directories(ccgs_eigen SYSTEM INTERFACE "${CCGS_EIGEN_INCLUDE_DIR}")
  add_library(Eigen3::Eigen ALIAS ccgs_eigen)
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

if(CCGS_BUILD_TESTS)
  # GoogleTest: the installed package, or its source tree given by CCGS_GTEST_SOURCE_DIR.
  set(CCGS_GTEST_SOURCE_DIR "" CACHE PATH "GoogleTest source tree (when no GTest package is installed)")
  if(CCGS_GTEST_SOURCE_DIR)
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    add_subdirectory("${CCGS_GTEST_SOURCE_DIR}" "${CMAKE_BINARY_DIR}/third_party/googletest" EXCLUDE_FROM_ALL)
    if(NOT TARGET GTest::gtest)  # googletest >= 1.11 defines the namespaced aliases itself
      add_library(GTest::gtest ALIAS gtest)
      add_library(GTest::gtest_main ALIAS gtest_main)
    endif()
  else()
    find_package(GTest REQUIRED)
  endif()
  include(GoogleTest)
endif()

# Header-only libraries the compute core's optimiser and benchmarks use: the installed package, or a
# header folder given by the cache variable (for machines without the Debian packages).
function(ccgs_header_dependency package target include_var description)
  set(${include_var} "" CACHE PATH "${description}")
  if(${include_var})
    add_library(ccgs_header_${package} INTERFACE)
    target_include_directories(ccgs_header_${package} SYSTEM INTERFACE "${${include_var}}")
    add_library(${target} ALIAS ccgs_header_${package})
  else()
    find_package(${package} REQUIRED)
  endif()
endfunction()
ccgs_header_dependency(nanoflann nanoflann::nanoflann CCGS_NANOFLANN_INCLUDE_DIR
                       "Folder holding nanoflann.hpp (when no nanoflann package is installed)")
ccgs_header_dependency(nlohmann_json nlohmann_json::nlohmann_json CCGS_JSON_INCLUDE_DIR
                       "Folder holding nlohmann/json.hpp (when no nlohmann_json package is installed)")

if(NOT CCGS_COMPUTE_CORE_ONLY)
  find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
  # OpenCV's core, imgproc and imgcodecs modules, found by header and library as their own Debian
  # packages (libopencv-{core,imgproc,imgcodecs}-dev) install them: libopencv-dev, which carries
  # OpenCV's CMake configuration, pulls in every module with Qt, VTK, FFmpeg and GStreamer
  # (about 300 packages a fresh machine would install for nothing). Targets opencv::<module>.
  find_path(CCGS_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED
            DOC "Folder holding OpenCV's opencv2/ headers")
  foreach(module core imgproc imgcodecs)
    find_library(CCGS_OPENCV_${module}_LIBRARY opencv_${module} REQUIRED DOC "OpenCV's ${module} library")
    if(NOT EXISTS "${CCGS_OPENCV_INCLUDE_DIR}/opencv2/${module}.hpp")
      message(FATAL_ERROR "OpenCV's ${module} header is missing from ${CCGS_OPENCV_INCLUDE_DIR} "
                          "(Debian: apt-get install libopencv-${module}-dev)")
    endif()
    add_library(opencv::${module} UNKNOWN IMPORTED)
    set_target_properties(opencv::${module} PROPERTIES IMPORTED_LOCATION "${CCGS_OPENCV_${module}_LIBRARY}"
                          INTERFACE_INCLUDE_DIRECTORIES "${CCGS_OPENCV_INCLUDE_DIR}")
    if(NOT module STREQUAL "core")
      set_target_properties(opencv::${module} PROPERTIES INTERFACE_LINK_LIBRARIES opencv::core)
    endif()
  endforeach()
  find_package(Open3D REQUIRED)
  find_package(assimp REQUIRED)
  find_package(TinyGLTF REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(yaml-cpp REQUIRED)
  find_package(TBB REQUIRED)
endif()
