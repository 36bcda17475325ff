# agents/dataset/: datasets on disk. World and the plain route log alone, so
# that training reads datasets without the planners, the agents or the renderer.
add_library(dreamtown_dataset dataset.cpp dataset_stats.cpp)
target_link_libraries(dreamtown_dataset PUBLIC dreamtown_world nlohmann_json::nlohmann_json
  PRIVATE OpenSSL::Crypto spdlog::spdlog)
target_compile_options(dreamtown_dataset PRIVATE ${DT_WARNINGS})
