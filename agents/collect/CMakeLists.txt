# agents/collect/: dataset collection, the expert with the Recorder sink
# (cameras, labels, HDF5), the frames Python observes, DAgger, steering noise
# and counterfactual branches.
add_library(dreamtown_collect collect.cpp recording.cpp branches.cpp recorder.cpp frame.cpp
  observer.cpp dagger.cpp steer_noise.cpp)
target_link_libraries(dreamtown_collect PUBLIC dreamtown_agents dreamtown_dataset dreamtown_render
  PRIVATE spdlog::spdlog)
target_compile_options(dreamtown_collect PRIVATE ${DT_WARNINGS})
