# libFuzzer harnesses, one per reader (configure with clang and -DCCGS_BUILD_FUZZERS=ON; scripts/fuzz
# does it, compiling everything with -fsanitize=fuzzer-no-link,address,undefined). Seed corpora
# live in fuzz/corpus/<harness>/.
set(fuzz_link_flags -fsanitize=fuzzer,address,undefined)
function(ccgs_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_DEPS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${name} PRIVATE ${fuzz_link_flags})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/fuzz")
endfunction()

ccgs_add_fuzzer(fuzz_ply SOURCES fuzz_ply.cc DEPS ccgs::io ccgs::scene)
ccgs_add_fuzzer(fuzz_npy SOURCES fuzz_npy.cc ${PROJECT_SOURCE_DIR}/plugins/pointmap_files/pointmap_files.cc
                DEPS ccgs::io ccgs::association)
ccgs_add_fuzzer(fuzz_image SOURCES fuzz_image.cc DEPS ccgs::io)
ccgs_add_fuzzer(fuzz_colmap SOURCES fuzz_colmap.cc DEPS ccgs::io)
ccgs_add_fuzzer(fuzz_dataset_text SOURCES fuzz_dataset_text.cc DEPS ccgs::io)
ccgs_add_fuzzer(fuzz_sam_folder SOURCES fuzz_sam_folder.cc ${PROJECT_SOURCE_DIR}/plugins/segmenter_maskfiles/mask_files.cc
                DEPS ccgs::io ccgs::association)
ccgs_add_fuzzer(fuzz_field_sidecar SOURCES fuzz_field_sidecar.cc DEPS ccgs::scene)
ccgs_add_fuzzer(fuzz_scene_config SOURCES fuzz_scene_config.cc DEPS ccgs::pipeline)
ccgs_add_fuzzer(fuzz_viewer_http SOURCES fuzz_viewer_http.cc DEPS ccgs::viewer ccgs::scene)
ccgs_add_fuzzer(fuzz_stage_outputs SOURCES fuzz_stage_outputs.cc DEPS ccgs::pipeline)
