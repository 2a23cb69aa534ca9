cmake_minimum_required(VERSION 3.25)
project(demlab VERSION 0.1.0 DESCRIPTION "2D DEM simulation service for strain-gradient experiments"
        LANGUAGES C CXX)   # C: FindHDF5's C component

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DEMLAB_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(DEMLAB_NATIVE "Build with -march=native (results then differ between machines)" OFF)
option(DEMLAB_WERROR "Treat warnings as errors" OFF)
option(DEMLAB_BUILD_TESTS "Build the tests" ON)
option(DEMLAB_BUILD_BENCH "Build the benchmarks" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED CONFIG COMPONENTS headers)   # Debian 12 default (libboost-dev)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
# libcrypto: HMAC of demlabd's pagination cursors; libssl: the CLI's https:// (Beast over TLS).
find_package(OpenSSL REQUIRED COMPONENTS Crypto SSL)
find_package(CLI11 CONFIG REQUIRED)
find_package(valijson CONFIG REQUIRED)   # unpacked into .deps/ by scripts/setup

# Flags every demlab target gets (third-party headers come in as SYSTEM through imported targets).
add_library(demlab_warnings INTERFACE)
target_compile_options(demlab_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${DEMLAB_WERROR}>:-Werror>)
# Boost 1.74 + GCC 12 + C++20: <utility> must precede asio headers (docs/building.md).
target_compile_options(demlab_warnings INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-include utility>)
if(DEMLAB_NATIVE)
  target_compile_options(demlab_warnings INTERFACE -march=native)
endif()
if(DEMLAB_SANITIZE)
  target_compile_options(demlab_warnings INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(demlab_warnings INTERFACE -fsanitize=address,undefined)
endif()

# The code version recorded in every payload is generated at build time: src/version.

set(DEMLAB_SOURCE_DIR ${CMAKE_SOURCE_DIR})
add_subdirectory(proto)
add_subdirectory(src)
foreach(dir server client)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(DEMLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEMLAB_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
