# Weight-free RGB-D segmenter (the algorithm lives in association_common, shared with the benchmark).
ccgs_add_plugin(NAME segmenter_rgbd SOURCES plugin.cc DEPS ccgs::association)
