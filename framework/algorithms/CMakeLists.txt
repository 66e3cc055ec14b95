# The shared algorithms at the bottom of the framework: a k-d tree, the linear-assignment solver,
# a voxel hash map and union-find. They depend on framework/core and the SDK types only, and are
# part of the compute core (the optimiser's neighbour searches use the k-d tree).
ccgs_add_library(NAME algorithms EXPORT_AS algorithms SOURCES point_index.cc linear_assignment.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk
  PRIVATE_DEPS nanoflann::nanoflann)
ccgs_add_test(NAME algorithms_test SOURCES algorithms_test.cc linear_assignment_test.cc DEPS ccgs::algorithms)
