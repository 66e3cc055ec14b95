# What the segmenter, pointmap and associator plugins share: mask-set helpers, the voxelised
# labelled field, the pointmap (CCGS) and 2D association algorithms, depth back-projection, the
# noisy-mask generator of the benchmarks, the RGB-D segmenter and a small analytic test scene.
ccgs_add_library(NAME association
  SOURCES box_room.cc depth_pointmap.cc frame_samples.cc label_field.cc mask_set.cc noisy_masks.cc
          pointmap_association.cc rgbd_segmentation.cc surface_prior.cc video2d_association.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk
  PRIVATE_DEPS ccgs::eval Eigen3::Eigen)
ccgs_add_test(NAME association_test SOURCES association_test.cc DEPS ccgs::association ccgs::eval)
ccgs_add_test(NAME rgbd_segmentation_test SOURCES rgbd_segmentation_test.cc DEPS ccgs::association ccgs::eval)
