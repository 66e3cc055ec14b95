# The exporter contract and the helpers every format shares.
ccgs_add_library(NAME export_common EXPORT_AS export_common SOURCES exporter.cc frame.cc PUBLIC_DEPS ccgs::scene ccgs::core ccgs::sdk)
