# The CCGS pointmap associator plugin and the association benchmark.
ccgs_add_plugin(NAME associator_pointmap SOURCES plugin.cc DEPS ccgs::association)
if(CCGS_BUILD_BENCHMARKS AND TARGET ccgs_synth AND TARGET ccgs_io)
  ccgs_add_program(NAME bench_association SOURCES bench_association.cc
                   DEPS ccgs::association ccgs::pointmap_depth_core ccgs::segmenter_noisy_gt_core
                        ccgs::segmenter_rgbd_core ccgs::eval ccgs::synth ccgs::io ccgs::core CLI11::CLI11
                        nlohmann_json::nlohmann_json)
endif()
