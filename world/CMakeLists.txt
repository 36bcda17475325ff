# world/: Town (static), World (dynamic, Bullet), weather, and the town map.
add_library(dreamtown_world
  geometry.cpp
  io.cpp
  town.cpp
  town_builder.cpp
  town_styles.cpp
  town_map.cpp
  weather.cpp
  vehicle.cpp
  world.cpp
  bev.cpp
)
target_include_directories(dreamtown_world PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dreamtown_world
  PUBLIC Eigen3::Eigen PkgConfig::BULLET nlohmann_json::nlohmann_json
  PRIVATE ${OpenCV_LIBS} spdlog::spdlog)
target_include_directories(dreamtown_world SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_world PRIVATE ${DT_WARNINGS})
