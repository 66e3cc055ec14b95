# What tests share and nothing else links: the analytic box room (RGB-D frames with ground-truth
# instances, no files), TempDir and RunCommand (a command line's exit code, stdout and stderr). A static library that is never installed.
add_library(ccgs_test_support STATIC box_room.cc temp_dir.cc run_command.cc)
add_library(ccgs::test_support ALIAS ccgs_test_support)
_ccgs_common(ccgs_test_support)
target_link_libraries(ccgs_test_support PUBLIC ccgs::core ccgs::sdk)
