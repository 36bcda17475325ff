# agents/: one library a folder (docs/architecture.md), from the bottom up:
#   dataset/    datasets on disk (the cleaning rule, manifest, verify, stats) and
#               the plain record an episode leaves (route log, infractions)
#   (this one)  the Agent interface and privileged drivers (the OMPL expert,
#               traffic, walkers, junction right of way), the episode set-up
#               (Scenario), the Episode loop, the route monitor and reward
#   collect/    dataset collection: the Recorder sink, frames, observers, DAgger
#               and steering noise
add_subdirectory(dataset)

add_library(dreamtown_agents route_follower.cpp route_cursor.cpp episode.cpp expert.cpp
  traffic.cpp walkers.cpp junction_arbiter.cpp scenario.cpp driven_scenario.cpp monitors.cpp
  reward.cpp)
target_link_libraries(dreamtown_agents PUBLIC dreamtown_planners dreamtown_towns dreamtown_dataset)
target_compile_options(dreamtown_agents PRIVATE ${DT_WARNINGS})

add_subdirectory(collect)
