# world/: one library a folder (docs/architecture.md), from the bottom up:
#   util/       files, JSON and YAML helpers, progress, charts (no Town)
#   (this one)  Town, World (Bullet), weather, rigs, BEV labels, the episode file
#   opendrive/  the OpenDRIVE format: read, sampled, written
#   towns/      where Towns come from: styles, the builder, OpenDRIVE import, the catalogue
#   render/     EGL cameras
add_subdirectory(util)

add_library(dreamtown_world
  command.cpp
  geometry.cpp
  town.cpp
  weather.cpp
  vehicle.cpp
  world.cpp
  world_statics.cpp
  world_state.cpp
  bev.cpp
  bev_images.cpp
  episode_file.cpp
  rig.cpp
)
target_link_libraries(dreamtown_world
  PUBLIC dreamtown_util Eigen3::Eigen PkgConfig::BULLET nlohmann_json::nlohmann_json
  PRIVATE ${OpenCV_LIBS} spdlog::spdlog yaml-cpp PkgConfig::HDF5)
target_include_directories(dreamtown_world SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_world PRIVATE ${DT_WARNINGS})

add_subdirectory(opendrive)
add_subdirectory(towns)
add_subdirectory(render)
