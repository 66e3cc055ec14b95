# Core utilities shared by every concern: checks, logging, parallel-for, progress, atomic files,
# timing, device selection, command-line values. Standard library only (plus the CUDA runtime when CUDA is built).
ccgs_add_library(NAME core EXPORT_AS core
  SOURCES atomic_file.cc command_line.cc crash_report.cc device.cc interrupt.cc log.cc output_paths.cc parallel_for.cc progress.cc
          spelling.cc staged_output.cc
          timer.cc
  PUBLIC_DEPS ccgs::sdk Threads::Threads)
if(CCGS_HAVE_CUDA)
  target_link_libraries(ccgs_core PRIVATE CUDA::cudart)
endif()
ccgs_add_test(NAME core_test SOURCES core_test.cc staged_output_test.cc DEPS ccgs::core)
