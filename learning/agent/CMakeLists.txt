# learning/agent/: the closed-loop driver, a trained run as an Agent with its
# cameras. The only part of learning/ that needs the agents, the planners'
# routes and the renderer.
add_library(dreamtown_policy mile_policy.cpp)
target_link_libraries(dreamtown_policy PUBLIC dreamtown_learning dreamtown_agents
  PRIVATE dreamtown_render ${TORCH_LIBRARIES} spdlog::spdlog)
target_include_directories(dreamtown_policy SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_compile_options(dreamtown_policy PRIVATE ${DT_WARNINGS})
target_precompile_headers(dreamtown_policy REUSE_FROM dreamtown_torch_pch)
