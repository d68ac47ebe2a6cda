include(GoogleTest)
# The tests read the tools' JSON with an independent, standard parser.
find_package(nlohmann_json 3 REQUIRED)

add_library(biped_test_support INTERFACE)
# The source root: tests check the residuals/ functors directly.
target_include_directories(biped_test_support INTERFACE
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(biped_test_support INTERFACE biped GTest::gtest GTest::gtest_main)

function(biped_add_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE biped_test_support)
  target_compile_options(${name} PRIVATE ${BIPED_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    BIPED_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BIPED_TOOLS_DIR="$<TARGET_FILE_DIR:inspect_model>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

biped_add_test(model_test)
biped_add_test(io_test)
biped_add_test(gait_io_test)
biped_add_test(residuals_test)
biped_add_test(hessian_jet_test)
biped_add_test(gait_problem_test)
biped_add_test(committed_gait_test)
biped_add_test(optimize_gait_test)
biped_add_test(rhc_controller_test)
biped_add_test(rhc_closed_loop_test)
biped_add_test(cost_to_go_test)
add_dependencies(optimize_gait_test optimize_gait bench_gait)
biped_add_test(inspect_model_test)
biped_add_test(simulator_test)
biped_add_test(pd_controller_test)
biped_add_test(gait_library_test)
biped_add_test(simulate_tool_test)
biped_add_test(bad_input_test)
add_dependencies(bad_input_test simulate optimize_gait inspect_model)
foreach(test io_test inspect_model_test simulate_tool_test pd_controller_test)
  target_link_libraries(${test} PRIVATE nlohmann_json::nlohmann_json)
endforeach()
add_dependencies(simulate_tool_test simulate)
add_dependencies(inspect_model_test inspect_model)
if(TARGET biped_ipopt)
  biped_add_test(ipopt_gait_nlp_test)
  target_link_libraries(ipopt_gait_nlp_test PRIVATE biped_ipopt)
  # bench_ipopt --quick as a smoke test: both solvers meet every tolerance and
  # agree on J1 to 1e-6 (its exit status); the timings are printed, never
  # asserted.  About 1 s.
  add_test(NAME bench_ipopt_quick COMMAND $<TARGET_FILE:bench_ipopt> --quick --repetitions=1)
  set_tests_properties(bench_ipopt_quick PROPERTIES TIMEOUT 60)
  # The same with Ceres at its best (the opt-in speed options): the same J1.
  add_test(NAME bench_ipopt_quick_speed_options
           COMMAND $<TARGET_FILE:bench_ipopt> --quick --ceres_speed_options --repetitions=1)
  set_tests_properties(bench_ipopt_quick_speed_options PROPERTIES TIMEOUT 60)
endif()

# The reproduction report's scripts (tools/experiments/make_report.py on small inputs, the
# experiments' limit search, the plots' kinematics against inspect_model), under
# Debian's interpreter as the scripts' shebangs.
add_test(NAME report_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report_test.py
          --inspect_model=$<TARGET_FILE:inspect_model>)
set_tests_properties(report_test PROPERTIES TIMEOUT 60)

# The Dask runner on a real cluster: dask-scheduler and two dask-worker on
# 127.0.0.1 (free ports, torn down), against a LocalCluster and a serial run,
# and a worker killed mid-run (Debian's python3-distributed).
add_test(NAME cluster_test
  COMMAND /usr/bin/python3 -W ignore ${CMAKE_CURRENT_SOURCE_DIR}/cluster_test.py
          --simulate=$<TARGET_FILE:simulate>)
# Its own bounds: 30 s for the cluster to come up, 120 s for a map after the
# kill; the whole under the sanitizers (a slower simulate) within 300 s.
set_tests_properties(cluster_test PROPERTIES TIMEOUT 300)
