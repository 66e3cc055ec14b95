# The plugin host: ELF checks, Boost.DLL loading, descriptor and ABI checks, option checks, typed
# object creation.
# Installed as ccgs::host: discovery, loading, option checks, creation, diagnostics. Only what
# host_api.h marks is exported from the library.
ccgs_add_library(NAME plugin SOURCES plugin_host.cc elf_check.cc search_path.cc EXPORT_AS host PRIVATE_HEADERS elf_check.h
  PUBLIC_DEPS ccgs::core ccgs::sdk
  PRIVATE_DEPS Boost::filesystem Boost::headers ${CMAKE_DL_LIBS})
set_target_properties(ccgs_plugin PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_definitions(ccgs_plugin PRIVATE CCGS_PLUGIN_DIR_FROM_LIB="${CCGS_PLUGIN_DIR_FROM_LIB}")
