# agents/: Agent interface, expert driver, traffic, walkers, the Episode loop
# (issue #4). Depends on planners/ and world/.
add_library(dreamtown_agents INTERFACE)
target_link_libraries(dreamtown_agents INTERFACE dreamtown_planners)
