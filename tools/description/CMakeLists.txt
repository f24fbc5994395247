# ff_description: robot descriptions (URDF) and scenarios (YAML), and their conversion to the
# firmware's and the simulator's plain parameter structs. Host only. It uses firmware/ and sim/
# headers that are plain structs (ff_firmware_params, and sim/dynamics/include for plant_model.hpp),
# and links neither core library.
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(ff_description STATIC
  urdf_loader.cpp
  scenario_loader.cpp
  converters.cpp
  bus_layout.cpp
)
target_include_directories(ff_description PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/sim/dynamics/include
)
# urdfdom's exported targets carry its include dirs, tinyxml and console_bridge.
target_link_libraries(ff_description
  PUBLIC Eigen3::Eigen ff_firmware_params ff_sim_faults ff_canopen_protocol
  PRIVATE urdfdom::urdfdom_model yaml-cpp ff_warnings
)

# CiA 306 EDS files and the offline check of a bus layout against them (eds.hpp, bus_check.hpp):
# host code that uses only hal/canopen's constants and the firmware's start-up conventions.
target_sources(ff_description PRIVATE eds_loader.cpp bus_check.cpp startup_table.cpp)
target_link_libraries(ff_description PUBLIC ff_canopen_protocol)
