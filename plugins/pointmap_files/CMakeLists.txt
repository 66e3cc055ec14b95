# Pointmaps from .npy files (DUSt3R / MASt3R global alignment output).
if(TARGET ccgs_io)
  ccgs_add_plugin(NAME pointmap_files SOURCES plugin.cc pointmap_files.cc DEPS ccgs::plugin_common ccgs::io)
  ccgs_add_test(NAME pointmap_files_test SOURCES pointmap_files_test.cc pointmap_files.cc
                DEPS ccgs::plugin_common ccgs::io ccgs::test_support)
endif()
