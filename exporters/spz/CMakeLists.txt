# SPZ (Niantic's compressed splat format, version 3: gzip over quantised attributes).
find_package(ZLIB REQUIRED)
ccgs_add_library(NAME export_spz EXPORT_AS export_spz SOURCES spz_exporter.cc PUBLIC_DEPS ccgs::export_common PRIVATE_DEPS ZLIB::ZLIB)
