# Instrumented code runs a few times slower: the sanitizer build gives its tests longer.
set(DT_TIMEOUT_SCALE 1)
if(DT_SANITIZE)
  set(DT_TIMEOUT_SCALE 4)
endif()
math(EXPR DT_UNIT_TIMEOUT "120 * ${DT_TIMEOUT_SCALE}")
math(EXPR DT_RENDER_TIMEOUT "300 * ${DT_TIMEOUT_SCALE}")

set(DT_EGL_TEST_ENV "")
if(DT_SANITIZE)
  # Both binaries render (the unit tests through collect). Mesa's driver,
  # loaded by EGL and unloaded by eglTerminate, leaves two 56-byte blocks that
  # only its own globals pointed to: once it is unloaded LSan reports them from
  # an unknown module, which no suppression can name. Preloaded, it stays
  # resident (as in any process that renders), and LSan still sees every leak
  # of ours.
  find_file(DT_SWRAST_DRI swrast_dri.so PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/dri
            NO_DEFAULT_PATH REQUIRED)
  set(DT_EGL_TEST_ENV ENVIRONMENT LD_PRELOAD=${DT_SWRAST_DRI})
endif()

add_executable(dreamtown_tests
  test_geometry.cpp
  test_town.cpp
  test_opendrive.cpp
  test_world.cpp
  test_fork.cpp
  test_imagine.cpp
  test_branches.cpp
  test_bev.cpp
  test_route.cpp
  test_leaderboard.cpp
  test_stats.cpp
  test_agents.cpp
  test_episode.cpp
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
  test_progress.cpp
  test_chart.cpp
)
target_link_libraries(dreamtown_tests PRIVATE dreamtown_world dreamtown_planners dreamtown_agents dreamtown_eval dreamtown_collect dreamtown_sequences dreamtown_bench GTest::gtest_main)

# Rendering needs an EGL device (Mesa's llvmpipe on CPU): its own binary.
add_executable(dreamtown_render_tests test_render.cpp test_render_looks.cpp test_shadows.cpp)
target_link_libraries(dreamtown_render_tests PRIVATE dreamtown_render dreamtown_bench GTest::gtest_main)
target_compile_options(dreamtown_render_tests PRIVATE ${DT_WARNINGS})
target_compile_definitions(dreamtown_render_tests PRIVATE DT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(dreamtown_render_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS fast TIMEOUT ${DT_RENDER_TIMEOUT} ${DT_EGL_TEST_ENV})
target_compile_options(dreamtown_tests PRIVATE ${DT_WARNINGS})
# The suite files under configs/suites are read from the source tree.
target_compile_definitions(dreamtown_tests PRIVATE DT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(dreamtown_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS fast TIMEOUT ${DT_UNIT_TIMEOUT} ${DT_EGL_TEST_ENV})

# The sanitizer build: the two test binaries above and the fuzzers, nothing
# that needs the dreamtown binary or libtorch.
if(DT_SANITIZE)
  add_subdirectory(fuzz)
  return()
endif()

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
add_test(NAME eval_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/eval_mpi_test.sh $<TARGET_FILE:dreamtown>)
set_tests_properties(eval_mpi PROPERTIES LABELS slow TIMEOUT 300)
add_test(NAME demo COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh $<TARGET_FILE:dreamtown>)
set_tests_properties(demo PROPERTIES LABELS slow TIMEOUT 900)
add_subdirectory(learning)

# Layers (docs/architecture.md): includes point down, no include loops, and
# training links no renderer, planner, agent or eval library. The link closure
# of dreamtown_learning is written at configure time from CMake's own graph.
function(dt_link_closure target out)
  set(seen "")
  set(todo ${target})
  while(todo)
    list(POP_FRONT todo t)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" t "${t}")
    if(t IN_LIST seen OR t MATCHES "^\\$<" OR t MATCHES "^-")
      continue()
    endif()
    list(APPEND seen ${t})
    if(TARGET ${t})
      get_target_property(kind ${t} TYPE)
      set(deps "")
      if(NOT kind STREQUAL "INTERFACE_LIBRARY")
        get_target_property(own ${t} LINK_LIBRARIES)
        if(own)
          list(APPEND deps ${own})
        endif()
      endif()
      get_target_property(iface ${t} INTERFACE_LINK_LIBRARIES)
      if(iface)
        list(APPEND deps ${iface})
      endif()
      list(APPEND todo ${deps})
    endif()
  endwhile()
  list(JOIN seen "\n" text)
  file(WRITE ${out} "${text}\n")
endfunction()
dt_link_closure(dreamtown_learning ${CMAKE_BINARY_DIR}/link_closure_dreamtown_learning.txt)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layers COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layers_test.py
  ${PROJECT_SOURCE_DIR}
  --closure ${CMAKE_BINARY_DIR}/link_closure_dreamtown_learning.txt
    dreamtown_render dreamtown_planners dreamtown_agents dreamtown_collect dreamtown_eval
    dreamtown_policy ompl EGL epoxy OpenGL
  --ldd $<TARGET_FILE:dreamtown_learning_tests> libompl libEGL libepoxy)
set_tests_properties(layers PROPERTIES LABELS fast TIMEOUT 60)
