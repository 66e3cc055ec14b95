# The samples are complete projects of their own, built out of tree by the sdk_out_of_tree_plugin
# test against the installed packages (thirdparty_segmenter against ccgs_sdk, host_app against
# ccgs). host_app is also built here, against the tree's own targets; both are installed as examples.
add_subdirectory(host_app)
include(GNUInstallDirs)
foreach(sample host_app thirdparty_segmenter)
  install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/${sample}/" DESTINATION "${CMAKE_INSTALL_DATADIR}/ccgs/examples/${sample}"
          COMPONENT runtime)
endforeach()
