# The CCGS optimiser: its logic as a library the tests and the benchmark link directly, and the
# plugin module that wraps it. The library is part of the compute core (it builds with
# CCGS_COMPUTE_CORE_ONLY): the training step runs on the CPU, or on CUDA when the toolkit is present.
set(optimizer_cuda_sources)
if(CCGS_HAVE_CUDA)
  set(optimizer_cuda_sources training_ops_cuda.cu)
endif()
ccgs_add_library(NAME optimizer_ccgs_core
  SOURCES optimizer_options.cc losses.cc loss_terms.cc planes.cc initialize.cc gaussian_state.cc densify.cc training_ops.cc
          trainer.cc memory_estimate.cc
  CUDA_SOURCES ${optimizer_cuda_sources}
  PUBLIC_DEPS ccgs::sdk ccgs::core ccgs::render ccgs::algorithms)
if(optimizer_cuda_sources)
  target_compile_definitions(ccgs_optimizer_ccgs_core PRIVATE CCGS_OPTIM_CUDA=1)
  set_target_properties(ccgs_optimizer_ccgs_core PROPERTIES CUDA_STANDARD 17)
endif()
ccgs_add_plugin(NAME optimizer_ccgs SOURCES optimizer_plugin.cc DEPS ccgs::optimizer_ccgs_core)

ccgs_add_test(NAME optimizer_ccgs_test
  SOURCES losses_test.cc loss_terms_test.cc densify_test.cc trainer_test.cc training_ops_test.cc memory_estimate_test.cc
  DEPS ccgs::optimizer_ccgs_core ccgs::eval)

# The train-only tool: trains a result folder's field from its stage folder (compute core only).
ccgs_add_program(NAME ccgs-train SOURCES train_tool.cc INSTALL
  DEPS ccgs::optimizer_ccgs_core ccgs::field_file ccgs::stages nlohmann_json::nlohmann_json)
ccgs_add_test(NAME train_tool_test SOURCES train_tool_test.cc
  DEPS ccgs::optimizer_ccgs_core ccgs::field_file ccgs::stages nlohmann_json::nlohmann_json)
if(TARGET train_tool_test)
  target_compile_definitions(train_tool_test PRIVATE CCGS_TRAIN_TOOL="$<TARGET_FILE:ccgs-train>")
  add_dependencies(train_tool_test ccgs-train)
endif()

if(CCGS_BUILD_BENCHMARKS)
  # The generated-room fit (--room) needs the dataset and generator libraries of the full build.
  set(bench_deps ccgs::optimizer_ccgs_core ccgs::eval ccgs::field_file nlohmann_json::nlohmann_json)
  if(TARGET ccgs_io AND TARGET ccgs_synth)
    list(APPEND bench_deps ccgs::io ccgs::synth)
  endif()
  ccgs_add_program(NAME bench_optimizer SOURCES bench_optimizer.cc DEPS ${bench_deps})
  if(TARGET ccgs_io AND TARGET ccgs_synth)
    target_compile_definitions(bench_optimizer PRIVATE CCGS_BENCH_ROOM=1)
  endif()
  # Both benchmarks on a small field and camera list written by the test.
  ccgs_add_test(NAME bench_field_test SOURCES bench_field_test.cc
                DEPS ccgs::render ccgs::field_file nlohmann_json::nlohmann_json)
  if(TARGET bench_field_test)
    target_compile_definitions(bench_field_test PRIVATE CCGS_BENCH_RENDER="$<TARGET_FILE:bench_render>"
                                                        CCGS_BENCH_OPTIMIZER="$<TARGET_FILE:bench_optimizer>")
    add_dependencies(bench_field_test bench_render bench_optimizer)
  endif()
endif()
