# The plugin host: ELF checks, Boost.DLL loading, descriptor and ABI checks, option checks, typed
# object creation.
ccgs_add_library(NAME plugin SOURCES plugin_host.cc elf_check.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk
  PRIVATE_DEPS Boost::filesystem Boost::headers ${CMAKE_DL_LIBS})
