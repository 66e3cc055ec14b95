# Benchmark tool: noisy masks from ground truth. The noise model is a small library of its own (the
# association benchmark and test link it); the plugin reads the ground-truth images.
ccgs_add_library(NAME segmenter_noisy_gt_core SOURCES noisy_masks.cc PUBLIC_DEPS ccgs::core ccgs::sdk)
if(TARGET ccgs_io)
  ccgs_add_plugin(NAME segmenter_noisy_gt SOURCES plugin.cc
                  DEPS ccgs::segmenter_noisy_gt_core ccgs::plugin_common ccgs::io)
endif()
