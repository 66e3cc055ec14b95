# The plugin host: Boost.DLL loading, descriptor checks, typed object creation.
ccgs_add_library(NAME plugin SOURCES plugin_host.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk
  PRIVATE_DEPS Boost::filesystem Boost::headers ${CMAKE_DL_LIBS})
