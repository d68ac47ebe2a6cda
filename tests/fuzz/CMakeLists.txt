# libFuzzer targets (-DBIPED_FUZZ=ON with clang, Debian's clang and
# libfuzzer-14-dev): the gait-file reader and the flagfile check, each built
# from just the sources it needs, with AddressSanitizer and
# UndefinedBehaviorSanitizer.  tools/scripts/run_tests.sh runs each for a
# bounded time on its seed corpus (tests/fuzz/corpus/).
set(BIPED_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)

function(biped_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/include
                                             ${PROJECT_SOURCE_DIR}/tools)
  target_link_libraries(${name} PRIVATE Eigen3::Eigen glog::glog)
  target_compile_options(${name} PRIVATE ${BIPED_FUZZ_FLAGS} ${BIPED_WARNINGS})
  target_link_options(${name} PRIVATE ${BIPED_FUZZ_FLAGS})
endfunction()

biped_add_fuzzer(gait_reader_fuzzer gait_reader_fuzzer.cc ${PROJECT_SOURCE_DIR}/src/gait.cc
                 ${PROJECT_SOURCE_DIR}/src/io.cc ${PROJECT_SOURCE_DIR}/src/model.cc)
biped_add_fuzzer(flagfile_fuzzer flagfile_fuzzer.cc ${PROJECT_SOURCE_DIR}/tools/tool_common.cc
                 ${PROJECT_SOURCE_DIR}/src/io.cc)
target_link_libraries(flagfile_fuzzer PRIVATE gflags)
