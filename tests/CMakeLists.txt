add_executable(dreamtown_tests
  test_geometry.cpp
  test_town.cpp
  test_world.cpp
  test_bev.cpp
  test_route.cpp
  test_leaderboard.cpp
  test_agents.cpp
  test_monitors.cpp
  test_motion.cpp
  test_expert.cpp
  test_traffic.cpp
  test_episode_file.cpp
  test_dataset.cpp
  test_sequences.cpp
  test_bev_iou.cpp
  test_vpq.cpp
  test_suites.cpp
)
target_link_libraries(dreamtown_tests PRIVATE dreamtown_world dreamtown_planners dreamtown_agents dreamtown_eval dreamtown_collect dreamtown_sequences dreamtown_bench GTest::gtest_main)

# Rendering needs an EGL device (Mesa's llvmpipe on CPU): its own binary.
add_executable(dreamtown_render_tests test_render.cpp)
target_link_libraries(dreamtown_render_tests PRIVATE dreamtown_render dreamtown_bench GTest::gtest_main)
target_compile_options(dreamtown_render_tests PRIVATE ${DT_WARNINGS})
gtest_discover_tests(dreamtown_render_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS fast TIMEOUT 300)
target_compile_options(dreamtown_tests PRIVATE ${DT_WARNINGS})
# The suite files under configs/suites are read from the source tree.
target_compile_definitions(dreamtown_tests PRIVATE DT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(dreamtown_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS fast TIMEOUT 120)

add_test(NAME cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:dreamtown>)
add_test(NAME collect COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/collect_test.sh $<TARGET_FILE:dreamtown> ${PROJECT_SOURCE_DIR}/README.md)
set_tests_properties(cli_errors PROPERTIES LABELS fast TIMEOUT 120)
set_tests_properties(collect PROPERTIES LABELS fast TIMEOUT 300)
add_test(NAME train COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train_test.sh $<TARGET_FILE:dreamtown>)
add_test(NAME mile_eval COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mile_eval_test.sh $<TARGET_FILE:dreamtown>)
set_tests_properties(train mile_eval PROPERTIES LABELS fast TIMEOUT 300 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
# OpenMPI on localhost: slow-labelled (ctest -L slow), it needs mpirun to work in the sandbox.
add_test(NAME collect_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/collect_mpi_test.sh $<TARGET_FILE:dreamtown>)
set_tests_properties(collect_mpi PROPERTIES LABELS slow TIMEOUT 300)
add_test(NAME demo COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh $<TARGET_FILE:dreamtown>)
set_tests_properties(demo PROPERTIES LABELS slow TIMEOUT 900)
add_subdirectory(learning)
