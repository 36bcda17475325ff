# agents/: the Agent interface and privileged drivers (the OMPL expert, traffic,
# walkers, junction right of way), the episode set-up (Scenario), the Episode
# loop and what an episode records about itself (route monitor, reward).
# Depends on planners/, world/.
add_library(dreamtown_agents route_follower.cpp route_cursor.cpp episode.cpp expert.cpp traffic.cpp
  walkers.cpp junction_arbiter.cpp scenario.cpp driven_scenario.cpp steer_noise.cpp dagger.cpp monitors.cpp reward.cpp)
target_link_libraries(dreamtown_agents PUBLIC dreamtown_planners)
target_compile_options(dreamtown_agents PRIVATE ${DT_WARNINGS})

# Datasets on disk: the cleaning rule, the manifest, verify and stats. World
# and the plain route log alone, so that training reads datasets without the
# planners, the agents or the renderer.
add_library(dreamtown_dataset dataset.cpp dataset_stats.cpp)
target_link_libraries(dreamtown_dataset PUBLIC dreamtown_world nlohmann_json::nlohmann_json
  PRIVATE OpenSSL::Crypto spdlog::spdlog)
target_compile_options(dreamtown_dataset PRIVATE ${DT_WARNINGS})

# Dataset collection: the expert with the Recorder sink (cameras, labels, HDF5).
add_library(dreamtown_collect collect.cpp recorder.cpp frame.cpp observer.cpp)
target_link_libraries(dreamtown_collect PUBLIC dreamtown_agents dreamtown_dataset dreamtown_render
  PRIVATE spdlog::spdlog)
target_compile_options(dreamtown_collect PRIVATE ${DT_WARNINGS})
