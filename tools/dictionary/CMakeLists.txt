# freefloat-dictionary: the controller's command, telemetry and event dictionary, generated from
# the firmware's macros (docs/dictionary.json; the test dictionary_current keeps that file equal
# to what the code says).
add_executable(freefloat-dictionary dictionary_main.cpp)
target_link_libraries(freefloat-dictionary PRIVATE ff_firmware ff_json ff_cli ff_warnings)
