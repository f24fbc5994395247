# The host simulator plant. Independent of firmware/: it must not include or link anything from it.
add_library(ff_sim STATIC
  dynamics/floating_base.cpp
  dynamics/plant.cpp
)
# Consumers include "ff/sim/dynamics/plant.hpp", "ff/sim/dynamics/floating_base.hpp",
# "ff/sim/dynamics/plant_model.hpp".
target_include_directories(ff_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/dynamics/include)
target_compile_features(ff_sim PUBLIC cxx_std_20)
target_link_libraries(ff_sim PUBLIC Eigen3::Eigen PRIVATE ff_warnings)

# The fault-injection spec (shared with the scenario loader, no dependencies).
# Consumers include "ff/sim/faults/fault_spec.hpp".
add_library(ff_sim_faults STATIC faults/fault_spec.cpp)
target_include_directories(ff_sim_faults PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/faults/include)
target_compile_features(ff_sim_faults PUBLIC cxx_std_20)
target_link_libraries(ff_sim_faults PRIVATE ff_warnings)

# The CANopen node emulators: CiA 402 joint drives, the navigation sensor, and the bus-side plant
# runner, and the fault-injecting port. Consumers include "ff/sim/drives/cia402_drive.hpp",
# "ff/sim/drives/bus_plant.hpp", "ff/sim/sensors/navigation_sensor.hpp", "ff/sim/faults/faulty_port.hpp".
# ff_hal_sim: the portable generator of the navigation node's error model (ff/hal/sim/random.hpp).
add_library(ff_emulators STATIC
  drives/canopen_slave.cpp
  drives/cia402_drive.cpp
  drives/bus_plant.cpp
  sensors/navigation_sensor.cpp
  faults/faulty_port.cpp
)
target_include_directories(ff_emulators PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/drives/include
  ${CMAKE_CURRENT_SOURCE_DIR}/sensors/include)
target_link_libraries(ff_emulators PUBLIC ff_sim ff_sim_faults ff_canopen_protocol ff_hal ff_hal_sim PRIVATE ff_warnings)
