# Benchmark tool: noisy masks from ground truth.
if(TARGET ccgs_io)
  ccgs_add_plugin(NAME segmenter_noisy_gt SOURCES plugin.cc DEPS ccgs::association ccgs::io)
endif()
