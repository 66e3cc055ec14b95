# The presets against their documentation (docs/DEVIATIONS.md) and the plugins' own defaults.
if(TARGET ccgs_association AND TARGET ccgs_optimizer_ccgs_core)
  ccgs_add_test(NAME deviations_test SOURCES deviations_test.cc
                DEPS ccgs::pipeline ccgs::association ccgs::optimizer_ccgs_core)
  target_compile_definitions(deviations_test PRIVATE CCGS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
