# The host framework, one library per concern. The compute core (core, algorithms, render, eval)
# builds alone.
add_subdirectory(core)
add_subdirectory(algorithms)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt")
  add_subdirectory(render)
endif()
if(CCGS_COMPUTE_CORE_ONLY)
  add_subdirectory(eval)  # the metrics the optimiser's tests and benchmark use; the dataset evaluation needs io
  add_subdirectory(io)    # the PLY tables only
  add_subdirectory(scene) # the field file and camera lists only
  add_subdirectory(stages)  # the stage folder ccgs-train reads
else()
  foreach(concern plugin io synth scene stages eval pipeline report run viewer cli)
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${concern}/CMakeLists.txt")
      add_subdirectory(${concern})
    endif()
  endforeach()
endif()
