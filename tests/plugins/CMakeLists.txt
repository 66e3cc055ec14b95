# Test plugins, built into their own folders (never installed):
#   good/  the four stage kinds, a duplicate id and a failing factory
#   bad/   another ABI, another standard library, a newer API, no entry point, a non-library .so
#   throwing/ a factory that throws (accepted at scan time, fails at creation)
#   crashing/ a segmenter that dereferences null on frame 2
#   codec_sealed/, codec_leaky/ a segmenter linking a static library, built with ccgs_add_plugin()
#             and built without it (exporting the library); the host test loads a shared copy first
set(good_dir "${CMAKE_CURRENT_BINARY_DIR}/good")
set(bad_dir "${CMAKE_CURRENT_BINARY_DIR}/bad")
set(throwing_dir "${CMAKE_CURRENT_BINARY_DIR}/throwing")
set(crashing_dir "${CMAKE_CURRENT_BINARY_DIR}/crashing")
set(kinds test_segmenter test_pointmap test_associator test_optimizer test_needs_model)
set(kind_index 1)
foreach(name ${kinds})
  ccgs_add_plugin(NAME ${name} SOURCES stage_plugins.cc OUTPUT_DIRECTORY ${good_dir} NO_INSTALL
                  DEFINITIONS TEST_PLUGIN_KIND=${kind_index})
  math(EXPR kind_index "${kind_index} + 1")
endforeach()
# Same id as test_segmenter: the second one found must be skipped.
ccgs_add_plugin(NAME test_zz_duplicate SOURCES stage_plugins.cc OUTPUT_DIRECTORY ${good_dir} NO_INSTALL
                DEFINITIONS TEST_PLUGIN_KIND=1)
set(mismatch_index 1)
foreach(name test_other_abi test_other_stdlib test_newer_api)
  ccgs_add_plugin(NAME ${name} SOURCES mismatched_plugins.cc OUTPUT_DIRECTORY ${bad_dir} NO_INSTALL
                  DEFINITIONS MISMATCH=${mismatch_index})
  math(EXPR mismatch_index "${mismatch_index} + 1")
endforeach()
ccgs_add_plugin(NAME test_throwing_factory SOURCES mismatched_plugins.cc OUTPUT_DIRECTORY ${throwing_dir}
                NO_INSTALL DEFINITIONS MISMATCH=4)
ccgs_add_plugin(NAME test_no_entry_point SOURCES no_entry_point.cc OUTPUT_DIRECTORY ${bad_dir} NO_INSTALL)
ccgs_add_plugin(NAME test_crashing SOURCES crashing_plugin.cc OUTPUT_DIRECTORY ${crashing_dir} NO_INSTALL)
set(CCGS_TEST_CRASHING_PLUGINS "${crashing_dir}" PARENT_SCOPE)

# The same library twice: shared (version 1, loaded by the host test) and static (version 2,
# linked into both codec plugins).
add_library(ccgs_test_codec_shared SHARED static_codec/codec.cc)
target_compile_definitions(ccgs_test_codec_shared PRIVATE CODEC_VERSION=1)
set_target_properties(ccgs_test_codec_shared PROPERTIES OUTPUT_NAME ccgs_test_codec)
add_library(ccgs_test_codec_static STATIC static_codec/codec.cc)
target_compile_definitions(ccgs_test_codec_static PRIVATE CODEC_VERSION=2)
set_target_properties(ccgs_test_codec_static PROPERTIES POSITION_INDEPENDENT_CODE ON)
set(codec_sealed_dir "${CMAKE_CURRENT_BINARY_DIR}/codec_sealed")
set(codec_leaky_dir "${CMAKE_CURRENT_BINARY_DIR}/codec_leaky")
ccgs_add_plugin(NAME test_codec_sealed SOURCES static_codec/codec_plugin.cc OUTPUT_DIRECTORY ${codec_sealed_dir}
                NO_INSTALL DEPS ccgs_test_codec_static DEFINITIONS PLUGIN_ID="org.ccgs.test.codec_sealed")
# As a plugin built by hand would be: a module with hidden visibility, but the static library's
# symbols left exported.
add_library(ccgs_plugin_test_codec_leaky MODULE static_codec/codec_plugin.cc)
target_link_libraries(ccgs_plugin_test_codec_leaky PRIVATE ccgs::sdk ccgs_test_codec_static)
target_compile_definitions(ccgs_plugin_test_codec_leaky PRIVATE PLUGIN_ID="org.ccgs.test.codec_leaky")
set_target_properties(ccgs_plugin_test_codec_leaky PROPERTIES
  OUTPUT_NAME ccgs_test_codec_leaky PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY "${codec_leaky_dir}"
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
set(CCGS_TEST_CODEC_SEALED_PLUGINS "${codec_sealed_dir}" PARENT_SCOPE)
set(CCGS_TEST_CODEC_LEAKY_PLUGINS "${codec_leaky_dir}" PARENT_SCOPE)
set(CCGS_TEST_BAD_PLUGINS_DIR "${bad_dir}" PARENT_SCOPE)
file(MAKE_DIRECTORY ${bad_dir})
file(WRITE "${bad_dir}/libnot_a_library.so" "this is a text file, not a shared library\n")
set(CCGS_TEST_PLUGIN_DIRS "${good_dir};${bad_dir};${throwing_dir}" PARENT_SCOPE)
add_custom_target(ccgs_test_plugins DEPENDS
  ccgs_plugin_test_segmenter ccgs_plugin_test_pointmap ccgs_plugin_test_associator ccgs_plugin_test_optimizer
  ccgs_plugin_test_needs_model ccgs_plugin_test_zz_duplicate ccgs_plugin_test_other_abi
  ccgs_plugin_test_other_stdlib ccgs_plugin_test_newer_api ccgs_plugin_test_throwing_factory
  ccgs_plugin_test_no_entry_point ccgs_plugin_test_crashing)
