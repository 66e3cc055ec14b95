# SOG (PlayCanvas's splat format: WebP images + meta.json in one zip), with libwebp from Debian.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebp)
find_package(ZLIB REQUIRED)
ccgs_add_library(NAME export_sog EXPORT_AS export_sog SOURCES sog_exporter.cc PUBLIC_DEPS ccgs::export_common
                 PRIVATE_DEPS PkgConfig::WEBP ZLIB::ZLIB nlohmann_json::nlohmann_json)
