# The association algorithms both associator plugins wrap: the pointmap (CCGS) associator with its
# voxelised labelled field and surface prior, and the 2D (video-style) baseline.
ccgs_add_library(NAME association
  SOURCES label_field.cc pointmap_association.cc surface_prior.cc video2d_association.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::algorithms ccgs::plugin_common
  PRIVATE_DEPS Eigen3::Eigen)
ccgs_add_test(NAME association_test SOURCES association_test.cc
              DEPS ccgs::association ccgs::pointmap_depth_core ccgs::segmenter_noisy_gt_core ccgs::eval
                   ccgs::test_support)
