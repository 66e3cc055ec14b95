# Weight-free RGB-D segmenter: the algorithm as a small library (the association benchmark and the
# test link it) and the plugin module that wraps it.
ccgs_add_library(NAME segmenter_rgbd_core SOURCES rgbd_segmentation.cc PUBLIC_DEPS ccgs::core ccgs::sdk
                 PRIVATE_DEPS ccgs::algorithms ccgs::plugin_common)
ccgs_add_plugin(NAME segmenter_rgbd SOURCES plugin.cc DEPS ccgs::segmenter_rgbd_core ccgs::plugin_common)
ccgs_add_test(NAME rgbd_segmentation_test SOURCES rgbd_segmentation_test.cc
              DEPS ccgs::segmenter_rgbd_core ccgs::eval ccgs::test_support)
