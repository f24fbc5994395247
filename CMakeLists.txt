cmake_minimum_required(VERSION 3.25)
project(freefloat VERSION 0.1.0 LANGUAGES CXX)

# Joint counts the firmware core is instantiated for (N is a compile-time parameter).
set(FF_JOINT_COUNTS 3 7 CACHE STRING "Joint counts the firmware core is built for")
option(FF_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FF_BUILD_TOOLS "Build the host tools (needs urdfdom, yaml-cpp, CLI11)" ON)
# Without the host tools: still build freefloat-fw, the controller application on SocketCAN from a
# stored configuration (FF_FW_SCENARIOS=0: no scenario loader, no simulator), with what it needs of
# tools/ (tools/realtime). For the cross Linux targets, which have no urdfdom or yaml-cpp.
option(FF_BUILD_FW_APP "Build freefloat-fw (stored configuration only) when FF_BUILD_TOOLS is off" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# ---- Sanitizers and fuzzers (tools/ci/sanitizers.sh, tools/ci/fuzz.sh). All off by default. ----
# FF_SANITIZE: sanitizers for every target of the build, e.g. "address,undefined" or "thread".
# Every finding is fatal (-fno-sanitize-recover=all), so a UB report fails its test.
set(FF_SANITIZE "" CACHE STRING "Sanitizers for every target (address,undefined | thread | empty: none)")
# FF_BUILD_FUZZERS: the libFuzzer harnesses of tests/fuzz (clang only); every target is then built
# with -fsanitize=fuzzer-no-link (coverage) besides FF_SANITIZE.
option(FF_BUILD_FUZZERS "Build the libFuzzer harnesses in tests/fuzz (clang)" OFF)
# FF_FUZZ_REPLAY: the same harnesses with a plain main() that runs the corpus and the regression
# inputs of tests/fuzz/corpus as ctest tests (label fuzz); any compiler.
option(FF_FUZZ_REPLAY "Replay the fuzz corpus through the harnesses as ctest tests" OFF)
if(FF_SANITIZE)
  add_compile_options(-fsanitize=${FF_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${FF_SANITIZE})
  # UBSan's vptr check needs the dynamic type's RTTI, which firmware/ (-fno-rtti) does not emit:
  # every virtual call from host code into the master or the executive would be reported.
  if(FF_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize=vptr)
  endif()
endif()
if(FF_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FF_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Warnings for every target of the project; firmware/ adds -Werror on top.
add_library(ff_warnings INTERFACE)
target_compile_options(ff_warnings INTERFACE -Wall -Wextra -Wpedantic -Wconversion -Wshadow)
# The sanitizer and fuzz builds use clang, whose -Wconversion also means -Wsign-conversion (gcc's
# does not, for C++): keep the same set of warnings as the gcc builds.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  target_compile_options(ff_warnings INTERFACE -Wno-sign-conversion)
endif()

# The rules of the control core: no exceptions, no RTTI, no Eigen heap.
add_library(ff_firmware_rules INTERFACE)
# -ffp-contract=off: no fused multiply-add unless the source says so, on every target (aarch64 and
# the Cortex-M7 have FMA, x86-64 without -march has not), so the firmware's doubles are rounded the
# same way everywhere and a target replays a host run bit for bit (tools/targets/).
target_compile_options(ff_firmware_rules INTERFACE -fno-exceptions -fno-rtti -ffp-contract=off -Werror)
# EIGEN_NO_MALLOC: any heap allocation by Eigen in the firmware is an error. In a build with
# assertions it is a runtime assert inside an inline Eigen function, and the linker keeps one copy of
# that function for a whole binary (ODR): in binaries that also link the simulator (which allocates,
# legitimately) the firmware's copy can end up guarding the simulator's allocations. The Debug
# instrumentation builds (coverage, sanitizers) therefore turn it off; the no-heap guarantee does not
# rest on it (no_heap_tests count every allocation, the target image links no allocator).
option(FF_EIGEN_NO_MALLOC "compile the firmware with EIGEN_NO_MALLOC" ON)
if(FF_EIGEN_NO_MALLOC)
  target_compile_definitions(ff_firmware_rules INTERFACE EIGEN_NO_MALLOC)
endif()

# ---- header-only host libraries of the tools: nlohmann/json (every JSON file written) and CLI11 ----
# ff_json and ff_cli carry them. On the host they are Debian's CMake packages. A cross build's
# find_package looks only in the target's sysroot (CMAKE_FIND_ROOT_PATH_MODE_PACKAGE/INCLUDE ONLY in
# toolchain/linux-cross.cmake), where these two host packages are not installed; and adding
# /usr/include itself to a cross compile would put the host's C library and kernel headers in front
# of the sysroot's. Being header-only and architecture-independent, they are taken from a
# directory of the build tree that holds nothing but a symbolic link to each of the two header
# trees (host-headers/nlohmann -> /usr/include/nlohmann, host-headers/CLI -> /usr/include/CLI).
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Generic" AND (FF_BUILD_TOOLS OR FF_BUILD_FW_APP))
  add_library(ff_json INTERFACE)
  add_library(ff_cli INTERFACE)
  if(CMAKE_CROSSCOMPILING)
    set(FF_HOST_HEADERS_ROOT /usr/include CACHE PATH "where the host's nlohmann/ and CLI/ header trees are")
    set(_hh ${CMAKE_BINARY_DIR}/host-headers)
    file(MAKE_DIRECTORY ${_hh})
    foreach(dir IN ITEMS nlohmann CLI)
      if(NOT EXISTS ${FF_HOST_HEADERS_ROOT}/${dir})
        message(FATAL_ERROR "${FF_HOST_HEADERS_ROOT}/${dir}: not found (Debian: nlohmann-json3-dev, libcli11-dev)")
      endif()
      file(CREATE_LINK ${FF_HOST_HEADERS_ROOT}/${dir} ${_hh}/${dir} SYMBOLIC)
    endforeach()
    target_include_directories(ff_json SYSTEM INTERFACE ${_hh})
    target_include_directories(ff_cli SYSTEM INTERFACE ${_hh})
  else()
    find_package(nlohmann_json 3.10 REQUIRED CONFIG)
    target_link_libraries(ff_json INTERFACE nlohmann_json::nlohmann_json)
    find_package(CLI11 REQUIRED CONFIG)
    target_link_libraries(ff_cli INTERFACE CLI11::CLI11)
  endif()
endif()

add_subdirectory(hal)
add_subdirectory(firmware)
# The bare-metal images (hal/baremetal is their port; the images themselves are not part of hal/).
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  add_subdirectory(tools/targets/images)
endif()
if(FF_BUILD_TOOLS)
  add_subdirectory(sim)
  add_subdirectory(tools)
elseif(FF_BUILD_FW_APP AND NOT CMAKE_SYSTEM_NAME STREQUAL "Generic")
  add_subdirectory(tools/realtime)
  add_subdirectory(tools/run)  # freefloat-fw only (tools/run/CMakeLists.txt)
endif()
if(FF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FF_BUILD_TOOLS AND (FF_BUILD_FUZZERS OR FF_FUZZ_REPLAY))
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
