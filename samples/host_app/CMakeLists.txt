ccgs_add_program(NAME ccgs_sample_host_app SOURCES host_app.cc DEPS ccgs::plugin ccgs::core)
