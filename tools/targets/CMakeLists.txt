# Host side of the target checks. ff-replay-input: a host CAN run's candump log into the
# bare-metal replay image's input (tools/targets/images/replay_format.hpp), checked on the host firmware
# first. Added to the host build by tools/CMakeLists.txt (add_subdirectory(targets)), or built on
# its own through tools/targets/host/ (tools/targets/ci_targets.sh does that if the host build lacks it).
add_executable(ff-replay-input make_replay_input.cpp)
target_include_directories(ff-replay-input PRIVATE ${freefloat_SOURCE_DIR}/tools/targets/images)
target_link_libraries(ff-replay-input PRIVATE ff_runner ff_description ff_firmware ff_candump ff_canopen_protocol ff_warnings)
