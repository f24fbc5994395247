# The command line: freefloat run|config|... (main.cpp). The run transports it drives, and the
# freefloat-fw / freefloat-sim processes it starts from this directory, are in tools/run.
add_executable(freefloat main.cpp)
target_link_libraries(freefloat PRIVATE ff_runner ff_campaign CLI11::CLI11 ff_warnings)
add_dependencies(freefloat freefloat-fw freefloat-sim)
