# agents/: Agent interface and privileged drivers (the OMPL expert, traffic,
# walkers, junction right of way and the Episode loop). Depends on planners/, world/.
add_library(dreamtown_agents route_follower.cpp route_cursor.cpp episode.cpp expert.cpp traffic.cpp
  walkers.cpp scenario.cpp steer_noise.cpp dagger.cpp)
target_link_libraries(dreamtown_agents PUBLIC dreamtown_planners)
target_compile_options(dreamtown_agents PRIVATE ${DT_WARNINGS})

# Dataset collection: the expert with the Recorder sink (cameras, labels, HDF5).
add_library(dreamtown_collect collect.cpp dataset.cpp)
target_link_libraries(dreamtown_collect PUBLIC dreamtown_agents dreamtown_render dreamtown_eval
  PRIVATE OpenSSL::Crypto spdlog::spdlog)
target_compile_options(dreamtown_collect PRIVATE ${DT_WARNINGS})
