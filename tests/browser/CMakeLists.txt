# `ccgs view` and report.html in headless chromium (tests/browser/viewer_browser_test.mjs), against
# a small generated result. Needs node, Debian's chromium and scripts/install_viewer's
# puppeteer-core; scripts/bootstrap installs all three. Screenshots: <build>/browser_screenshots.
find_program(CCGS_NODE node)
set(CCGS_CHROMIUM "/usr/bin/chromium" CACHE FILEPATH "Chromium the browser tests drive headless")
set(e2e_plugins ccgs_plugin_segmenter_noisy_gt ccgs_plugin_pointmap_depth ccgs_plugin_associator_pointmap
                ccgs_plugin_optimizer_ccgs)
if(CCGS_NODE AND TARGET ccgs_viewer)
  add_test(NAME viewer_browser_test
           COMMAND ${CCGS_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_browser_test.mjs
             --tool $<TARGET_FILE:ccgs_tool> --work ${CMAKE_CURRENT_BINARY_DIR}/work
             --shots ${PROJECT_BINARY_DIR}/browser_screenshots --modules ${CCGS_VIEWER_NODE_MODULES}
             --chromium ${CCGS_CHROMIUM})
  set_tests_properties(viewer_browser_test PROPERTIES TIMEOUT 400 LABELS browser)
endif()
