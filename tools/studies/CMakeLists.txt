# The studies: runs that answer a question of the method rather than run the product.
# The singularity claim: the transpose law (through the controller application) beside the RMRC
# baseline (control::RmrcLaw) in the same plant: freefloat-singularity SCENARIO --out DIR.
add_library(ff_singularity STATIC singularity.cpp)
target_include_directories(ff_singularity PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ff_singularity PUBLIC ff_description PRIVATE ff_runner ff_firmware ff_sim ff_hal_sim ff_json ff_warnings)
add_executable(freefloat-singularity singularity_main.cpp)
target_link_libraries(freefloat-singularity PRIVATE ff_singularity CLI11::CLI11 ff_warnings)
