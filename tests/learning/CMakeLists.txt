# learning/'s tests: MILE's config, model, Lift-Splat geometry and losses. They
# include torch (the internal headers of learning/), so they take torch's
# include paths themselves and reuse learning/'s precompiled torch header
# (dreamtown_torch_pch: torch's flags alone, so gtest's definitions do not matter).
# Torch's imported targets are directory-scoped: find it here too.
find_package(Torch REQUIRED QUIET)
add_executable(dreamtown_learning_tests
  test_mile_config.cpp
  test_mile_model.cpp
  test_mile_modules.cpp
  test_losses.cpp
  test_distributed.cpp
  test_warm_start.cpp
)
# Training's tests link the training library alone: no renderer, no planners, no
# agents, no eval (tests/layers_test.py checks the binary with ldd).
target_link_libraries(dreamtown_learning_tests PRIVATE
  dreamtown_learning ${TORCH_LIBRARIES} GTest::gtest_main)
target_include_directories(dreamtown_learning_tests SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_compile_options(dreamtown_learning_tests PRIVATE ${DT_WARNINGS})
target_precompile_headers(dreamtown_learning_tests REUSE_FROM dreamtown_torch_pch)
# The header was compiled for libraries (-fPIC): an executable reusing it must match.
set_target_properties(dreamtown_learning_tests PROPERTIES POSITION_INDEPENDENT_CODE OFF)
target_compile_options(dreamtown_learning_tests PRIVATE -fPIC)
set_source_files_properties(test_mile_config.cpp PROPERTIES
  SKIP_PRECOMPILE_HEADERS ON
  COMPILE_DEFINITIONS DT_MILE_YAML_PATH="${PROJECT_SOURCE_DIR}/configs/mile.yaml")
# The data-parallel test runs `dreamtown train` as two ranks.
target_compile_definitions(dreamtown_learning_tests PRIVATE DT_BINARY="$<TARGET_FILE:dreamtown>")
add_dependencies(dreamtown_learning_tests dreamtown)
include(GoogleTest)
# OpenMP's threads spin while they wait: on a machine busy with other work
# (a build) every small op then waits for a descheduled thread, 10-100x slower.
gtest_discover_tests(dreamtown_learning_tests DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS fast TIMEOUT 120 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

# The closed-loop MilePolicy: a trained run driving an Episode with its cameras.
add_executable(dreamtown_policy_tests test_mile_policy.cpp)
target_link_libraries(dreamtown_policy_tests PRIVATE
  dreamtown_policy dreamtown_render ${TORCH_LIBRARIES} GTest::gtest_main)
target_include_directories(dreamtown_policy_tests SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_compile_options(dreamtown_policy_tests PRIVATE ${DT_WARNINGS})
target_precompile_headers(dreamtown_policy_tests REUSE_FROM dreamtown_torch_pch)
# The header was compiled for libraries (-fPIC): an executable reusing it must match.
set_target_properties(dreamtown_policy_tests PROPERTIES POSITION_INDEPENDENT_CODE OFF)
target_compile_options(dreamtown_policy_tests PRIVATE -fPIC)
target_compile_definitions(dreamtown_policy_tests PRIVATE DT_BINARY="$<TARGET_FILE:dreamtown>")
add_dependencies(dreamtown_policy_tests dreamtown)
gtest_discover_tests(dreamtown_policy_tests DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS fast TIMEOUT 120 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
