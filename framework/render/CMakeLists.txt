# The differentiable Gaussian splatting rasteriser: CPU back end always, CUDA when the toolkit is
# present. Depends on the SDK and framework/core only (it is part of the compute core).
set(render_cuda_sources)
if(CCGS_HAVE_CUDA)
  set(render_cuda_sources rasterizer_cuda.cu image_loss_cuda.cu)
endif()
# image_loss.h stays out of the install: its inputs come from the per-element body
# (image_loss_impl.h), which is internal; the optimiser and the metrics use it in the tree.
ccgs_add_library(NAME render EXPORT_AS render PRIVATE_HEADERS image_loss.h
  SOURCES device_array.cc field_render.cc image_loss.cc rasterizer.cc rasterizer_cpu.cc
  CUDA_SOURCES ${render_cuda_sources}
  PUBLIC_DEPS ccgs::core ccgs::sdk Eigen3::Eigen)
if(CCGS_HAVE_CUDA)
  target_link_libraries(ccgs_render PRIVATE CUDA::cudart)
  if(render_cuda_sources)
    target_compile_definitions(ccgs_render PRIVATE CCGS_RENDER_CUDA=1)
    # This CMake cannot pass a CUDA20 dialect to nvcc; the kernels need only C++17.
    set_target_properties(ccgs_render PROPERTIES CUDA_STANDARD 17)
  endif()
endif()

ccgs_add_test(NAME render_test
  SOURCES rasterizer_test.cc maths_test.cc rasterizer_cuda_test.cc
  DEPS ccgs::render)

if(CCGS_BUILD_BENCHMARKS)
  ccgs_add_program(NAME bench_render SOURCES bench_render.cc DEPS ccgs::render ccgs::field_file)
endif()
