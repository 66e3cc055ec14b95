# The SDK: header-only, standard library only, installable alone as the CMake package ccgs_sdk.
add_library(ccgs_sdk INTERFACE)
add_library(ccgs::sdk ALIAS ccgs_sdk)
target_include_directories(ccgs_sdk INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(ccgs_sdk INTERFACE cxx_std_20)
set_target_properties(ccgs_sdk PROPERTIES EXPORT_NAME sdk)

include(CMakePackageConfigHelpers)
set(CCGS_SDK_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/ccgs_sdk")
install(TARGETS ccgs_sdk EXPORT ccgs_sdkTargets COMPONENT sdk)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT sdk)
install(EXPORT ccgs_sdkTargets NAMESPACE ccgs:: DESTINATION ${CCGS_SDK_CMAKE_DIR} COMPONENT sdk)
configure_package_config_file(ccgs_sdkConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/ccgs_sdkConfig.cmake"
                              INSTALL_DESTINATION ${CCGS_SDK_CMAKE_DIR}
                              PATH_VARS CCGS_PLUGIN_SUBDIR)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/ccgs_sdkConfigVersion.cmake"
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/ccgs_sdkConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/ccgs_sdkConfigVersion.cmake"
              "${CMAKE_CURRENT_SOURCE_DIR}/cmake/ccgs_add_plugin.cmake"
        DESTINATION ${CCGS_SDK_CMAKE_DIR} COMPONENT sdk)
