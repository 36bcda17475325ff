# bench/: the measured workloads behind `dreamtown bench ...`, and Google
# Benchmark binaries over the same code.
add_library(dreamtown_bench sim_bench.cpp soak.cpp fork_bench.cpp)
target_link_libraries(dreamtown_bench PUBLIC dreamtown_agents dreamtown_eval PRIVATE spdlog::spdlog)
target_compile_options(dreamtown_bench PRIVATE ${DT_WARNINGS})

if(DT_SANITIZE)
  return()
endif()

add_executable(bench_world bench_world.cpp)
target_link_libraries(bench_world PRIVATE dreamtown_bench benchmark::benchmark)
target_compile_options(bench_world PRIVATE ${DT_WARNINGS})

add_executable(bench_bev bench_bev.cpp)
target_link_libraries(bench_bev PRIVATE dreamtown_bench benchmark::benchmark)
target_compile_options(bench_bev PRIVATE ${DT_WARNINGS})
