# What the segmenter, pointmap and associator plugins share: mask-set helpers (building, checking,
# compacting ids) and the per-frame sampling the associators and pointmap providers check frames with.
ccgs_add_library(NAME plugin_common SOURCES mask_set.cc frame_samples.cc PUBLIC_DEPS ccgs::core ccgs::sdk)
