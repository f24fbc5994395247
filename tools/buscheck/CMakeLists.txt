# freefloat-buscheck: the offline bus-file check and the start-up SDO table generator. The program is
# buscheck_cli.cpp (a library, so that tests can run it with a loader of their own); main.cpp gives
# it the bus-file loader, load_bus_layout (tools/description/bus_layout.cpp). The executable is
# placed beside the freefloat command line.
add_library(ff_buscheck_cli STATIC buscheck_cli.cpp)
target_include_directories(ff_buscheck_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${PROJECT_SOURCE_DIR}/tools/run/include)
target_link_libraries(ff_buscheck_cli PUBLIC ff_description PRIVATE ff_cli ff_warnings)

# Only where the bus-file loader is part of ff_description.
if(EXISTS ${PROJECT_SOURCE_DIR}/tools/description/bus_layout.cpp)
  add_executable(freefloat-buscheck main.cpp)
  target_link_libraries(freefloat-buscheck PRIVATE ff_buscheck_cli ff_warnings)
  set_target_properties(freefloat-buscheck PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools/freefloat)
endif()
