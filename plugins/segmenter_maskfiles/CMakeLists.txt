# Precomputed masks from files (SAM output folders, id PNGs).
if(TARGET ccgs_io)
  ccgs_add_plugin(NAME segmenter_maskfiles SOURCES plugin.cc mask_files.cc DEPS ccgs::plugin_common ccgs::io)
  ccgs_add_test(NAME segmenter_maskfiles_test SOURCES mask_files_test.cc mask_files.cc
                DEPS ccgs::plugin_common ccgs::io ccgs::test_support)
endif()
