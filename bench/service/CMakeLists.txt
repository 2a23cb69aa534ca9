# Standalone: cmake -S bench/service -B build-bench-service && cmake --build build-bench-service
# (bench/service/run.sh does this). Not part of ctest.
cmake_minimum_required(VERSION 3.25)
project(demlab_service_bench LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(Threads REQUIRED)
add_executable(demlab-loadgen loadgen.cpp)
target_compile_options(demlab-loadgen PRIVATE -Wall -Wextra)
target_link_libraries(demlab-loadgen PRIVATE Threads::Threads)
