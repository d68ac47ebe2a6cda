# Helpers shared by the command-line tools.
add_library(biped_tool_common STATIC tool_common.cc)
target_include_directories(biped_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(biped_tool_common PUBLIC biped gflags)  # the library itself has no flags
target_compile_options(biped_tool_common PRIVATE ${BIPED_WARNINGS})

function(biped_add_tool name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE biped_tool_common)
  target_compile_options(${name} PRIVATE ${BIPED_WARNINGS})
endfunction()

biped_add_tool(inspect_model)
biped_add_tool(optimize_gait)
# The gait problem's flags, for the tools that state it (optimize_gait, bench_gait).
add_library(biped_gait_flags STATIC gait_flags.cc)
target_link_libraries(biped_gait_flags PUBLIC biped_tool_common)
target_compile_options(biped_gait_flags PRIVATE ${BIPED_WARNINGS})
target_link_libraries(optimize_gait PRIVATE biped_gait_flags)
biped_add_tool(simulate)

add_subdirectory(bench)
