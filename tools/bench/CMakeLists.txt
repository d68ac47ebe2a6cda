# Benchmarks: bench_gait and bench_ipopt are gflags tools that print medians
# (one cold optimization is far longer than Google Benchmark's loop wants);
# the others are Google Benchmark binaries.
biped_add_tool(bench_gait)
target_link_libraries(bench_gait PRIVATE biped_gait_flags)
if(TARGET biped_ipopt)
  biped_add_tool(bench_ipopt)
  target_link_libraries(bench_ipopt PRIVATE biped_ipopt)
endif()

if(BIPED_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    function(biped_add_benchmark name)
      add_executable(${name} ${name}.cc)
      target_link_libraries(${name} PRIVATE biped benchmark::benchmark)
      target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})  # "tests/...", "residuals/..."
      target_compile_options(${name} PRIVATE ${BIPED_WARNINGS})
    endfunction()
    biped_add_benchmark(bench_model)
    biped_add_benchmark(bench_rhc)
    target_compile_definitions(bench_rhc PRIVATE BIPED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    biped_add_benchmark(bench_simulate)
    target_compile_definitions(bench_simulate PRIVATE BIPED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  else()
    message(STATUS "Google Benchmark not found: benchmark binaries are not built")
  endif()
endif()
