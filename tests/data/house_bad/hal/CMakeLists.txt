# A fixture for tools/ci/house_check.py: a HAL port linking the core.
target_link_libraries(ff_hal_bad PRIVATE ff_firmware)
