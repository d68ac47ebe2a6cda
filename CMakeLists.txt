# Energy-efficient walking control for a planar 5-link biped: offline gait
# optimization and receding horizon control on Ceres Solver.
cmake_minimum_required(VERSION 3.16)
project(biped_rhc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(BIPED_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BIPED_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BIPED_BUILD_BENCHMARKS "Build the Google Benchmark binaries in tools/ (needs libbenchmark-dev)" ON)
option(BIPED_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(glog REQUIRED)
find_package(gflags REQUIRED)

if(BIPED_SANITIZE)
  # -O1 keeps Jet-heavy tests fast enough; frame pointers give readable reports.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -O1)
  add_link_options(-fsanitize=address,undefined)
  # Eigen stops trusting glibc's 16-byte malloc alignment under ASan
  # (__SANITIZE_ADDRESS__) and switches to its own offset-storing allocator,
  # while Debian's libceres (built without ASan) uses plain malloc: an Eigen
  # object allocated on one side and freed on the other (e.g. the matrices in
  # ceres::GradientChecker::ProbeResults) is then a heap-buffer-overflow.
  # Keep the library's allocation convention.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Warnings for our own targets only (Eigen and Ceres headers are system headers).
set(BIPED_WARNINGS -Wall -Wextra)

add_library(biped
  src/cost_to_go.cc
  src/gait.cc
  src/gait_problem.cc
  src/gait_transcription.cc
  src/gait_reference.cc
  src/gait_library.cc
  src/rhc_controller.cc
  src/io.cc
  src/model.cc
  src/pd_controller.cc
  src/simulation_output.cc
  src/simulator.cc
)
add_library(biped::biped ALIAS biped)
target_include_directories(biped
  PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE
    ${PROJECT_SOURCE_DIR})  # residuals/ is included as "residuals/..."
target_link_libraries(biped PUBLIC Ceres::ceres Eigen3::Eigen glog::glog)
target_compile_features(biped PUBLIC cxx_std_17)
target_compile_options(biped PRIVATE ${BIPED_WARNINGS})

# IPOPT is optional: only the solver comparison (tools/bench_ipopt and its
# test) needs it; the main and test commands work without it.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
endif()
if(IPOPT_FOUND)
  message(STATUS "IPOPT ${IPOPT_VERSION} found: building biped_ipopt, bench_ipopt and its test")
  add_library(biped_ipopt src/ipopt_gait_nlp.cc)
  target_link_libraries(biped_ipopt PUBLIC biped PkgConfig::IPOPT)
  target_include_directories(biped_ipopt PRIVATE ${PROJECT_SOURCE_DIR})  # residuals/
  target_compile_options(biped_ipopt PRIVATE ${BIPED_WARNINGS})
else()
  message(STATUS "IPOPT not found (Debian: coinor-libipopt-dev): bench_ipopt is not built")
endif()

# The package: find_package(biped) and biped::biped from another CMake project
# (examples/consumer).  The IPOPT comparison and the tools are not installed.
install(TARGETS biped EXPORT bipedTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/biped DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h"
  PATTERN "ipopt_gait_nlp.h" EXCLUDE)  # belongs to biped_ipopt
set(BIPED_CONFIG_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/biped)
install(EXPORT bipedTargets NAMESPACE biped:: DESTINATION ${BIPED_CONFIG_DIR})
configure_package_config_file(cmake/bipedConfig.cmake.in
  ${PROJECT_BINARY_DIR}/bipedConfig.cmake
  INSTALL_DESTINATION ${BIPED_CONFIG_DIR})
# 0.x: a new minor version may break the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/bipedConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/bipedConfig.cmake
              ${PROJECT_BINARY_DIR}/bipedConfigVersion.cmake
        DESTINATION ${BIPED_CONFIG_DIR})

add_subdirectory(tools)

if(BIPED_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(BIPED_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "BIPED_FUZZ needs clang (libFuzzer): configure with CMAKE_CXX_COMPILER=clang++")
  endif()
  add_subdirectory(tests/fuzz)
endif()
