# A program that uses the installed library: configure with
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<biped's install prefix>
cmake_minimum_required(VERSION 3.16)
project(biped_consumer LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(biped 0.1 REQUIRED)

add_executable(biped_consumer main.cc)
target_link_libraries(biped_consumer PRIVATE biped::biped)
