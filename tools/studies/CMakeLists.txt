# The studies: runs that answer a question of the method rather than run the product.
# The singularity claim: the transpose law (through the controller application) beside the RMRC
# baseline (control::RmrcLaw) in the same plant: freefloat-singularity SCENARIO --out DIR.
add_library(ff_singularity STATIC singularity.cpp)
target_include_directories(ff_singularity PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ff_singularity PUBLIC ff_description PRIVATE ff_runner ff_firmware ff_sim ff_hal_sim ff_json ff_warnings)
add_executable(freefloat-singularity singularity_main.cpp)
target_link_libraries(freefloat-singularity PRIVATE ff_singularity CLI11::CLI11 ff_warnings)

# The coupling of joint rates and base rotation along a 7-joint run's log (the reaction null space):
# freefloat-coupling SCENARIO LOG.csv --out OUT.csv.
if(7 IN_LIST FF_JOINT_COUNTS)
  add_executable(freefloat-coupling coupling.cpp)
  target_include_directories(freefloat-coupling PRIVATE ${PROJECT_SOURCE_DIR}/tools/run/include)
  target_link_libraries(freefloat-coupling PRIVATE ff_description ff_firmware CLI11::CLI11 ff_warnings)
endif()
