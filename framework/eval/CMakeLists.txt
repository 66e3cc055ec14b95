# Metrics: 2D mask metrics (mIoU_s, mIoU_m) and field metrics (PSNR, SSIM, mIoU_3D, Chamfer).
# Every .cc here is part of the library; every *_test.cc is its own test binary.
file(GLOB eval_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cc")
list(FILTER eval_sources EXCLUDE REGEX "_test\\.cc$")
set(eval_deps ccgs::core ccgs::sdk Eigen3::Eigen)
foreach(optional ccgs_io ccgs_render)
  if(TARGET ${optional})
    list(APPEND eval_deps ${optional})
  endif()
endforeach()
if(eval_sources)
  ccgs_add_library(NAME eval SOURCES ${eval_sources} PUBLIC_DEPS ${eval_deps}
                   PRIVATE_DEPS nanoflann::nanoflann)
  file(GLOB eval_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc")
  foreach(test_source ${eval_tests})
    get_filename_component(test_name ${test_source} NAME_WE)
    ccgs_add_test(NAME eval_${test_name} SOURCES ${test_source} DEPS ccgs::eval)
  endforeach()
endif()
