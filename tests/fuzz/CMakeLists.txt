# libFuzzer targets (the sanitizer build only, `make sanitize`): the parsers of
# what users hand the tool. Each has a seed corpus in corpus/NAME/ and a short
# seeded run as a ctest test (label fuzz): a fresh work corpus in the build
# folder, so every run is the same run and the source tree is never written.
# Findings (crashing inputs) go to ${CMAKE_BINARY_DIR}/fuzz-findings/.
set(DT_FUZZ_RUNS_suite 50000 CACHE STRING "executions of the suite fuzzer's short run")
set(DT_FUZZ_RUNS_mile_config 15000 CACHE STRING "executions of the MILE config fuzzer's short run")
set(DT_FUZZ_RUNS_episode_file 1500 CACHE STRING "executions of the episode file fuzzer's short run")
set(DT_FUZZ_RUNS_manifest 50000 CACHE STRING "executions of the manifest fuzzer's short run")
set(DT_FUZZ_RUNS_score_log 50000 CACHE STRING "executions of the score log fuzzer's short run")
set(DT_FUZZ_RUNS_opendrive 20000 CACHE STRING "executions of the OpenDRIVE fuzzer's short run")
set(DT_FUZZ_RUNS_state 20000 CACHE STRING "executions of the state fuzzer's short run")

function(dt_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE ${DT_WARNINGS} -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE
    DT_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/corpus")
  add_test(NAME fuzz_${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}>
      ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_BINARY_DIR}/work_${name}
      ${CMAKE_BINARY_DIR}/fuzz-findings ${DT_FUZZ_RUNS_${name}})
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT 600)
endfunction()

dt_fuzzer(suite dreamtown_eval)
dt_fuzzer(mile_config dreamtown_mile_config)
dt_fuzzer(episode_file dreamtown_dataset)
dt_fuzzer(manifest dreamtown_dataset)
dt_fuzzer(score_log dreamtown_eval)
dt_fuzzer(opendrive dreamtown_towns)
dt_fuzzer(state dreamtown_agents dreamtown_towns)
