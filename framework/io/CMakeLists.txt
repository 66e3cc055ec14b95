# Reading and writing files: images, NumPy arrays, PLY tables, and the dataset readers.
# OpenCV is used only inside the .cc files. The PLY tables, the checked opening of input files and
# the resource limits need nothing beyond core: they are a library of their own that the compute
# core builds too (benchmarks read a user's field with it).
ccgs_add_library(NAME io_base EXPORT_AS io_base SOURCES input_file.cc limits.cc ply.cc PUBLIC_DEPS ccgs::core ccgs::sdk)
if(CCGS_COMPUTE_CORE_ONLY)
  return()
endif()
ccgs_add_library(NAME io EXPORT_AS io
  SOURCES image_io.cc npy.cc dataset.cc dataset_replica.cc dataset_scannet.cc dataset_colmap.cc dataset_nerfstudio.cc undistort.cc scannet_instances.cc instance_ground_truth.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::io_base
  PRIVATE_DEPS opencv::core opencv::imgproc opencv::imgcodecs nlohmann_json::nlohmann_json)
ccgs_add_test(NAME io_files_test SOURCES image_io_test.cc npy_test.cc ply_test.cc DEPS ccgs::io)
ccgs_add_test(NAME io_dataset_test SOURCES dataset_test.cc dataset_distorted_test.cc DEPS ccgs::io nlohmann_json::nlohmann_json)
if(CCGS_BUILD_BENCHMARKS)
  ccgs_add_program(NAME bench_ply SOURCES bench_ply.cc DEPS ccgs::io)
endif()
