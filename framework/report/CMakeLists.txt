# What a run leaves for people to read: the progress log written while it goes and report.html,
# one self-contained page of tables, plots (inline SVG) and images (inlined) made from the result.
ccgs_add_library(NAME report EXPORT_AS report
  SOURCES progress_log.cc html.cc run_report.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk nlohmann_json::nlohmann_json
  PRIVATE_DEPS ccgs::io ccgs::scene ccgs::render)
ccgs_add_test(NAME report_test SOURCES report_test.cc DEPS ccgs::report ccgs::scene ccgs::io)
