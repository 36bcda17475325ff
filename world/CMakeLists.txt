# world/: Town (static), World (dynamic, Bullet), weather, the town map, BEV labels and the
# episode recording format (HDF5).
add_library(dreamtown_world
  command.cpp
  geometry.cpp
  opendrive.cpp
  opendrive_import.cpp
  opendrive_export.cpp
  io.cpp
  town.cpp
  town_builder.cpp
  town_scenery.cpp
  town_styles.cpp
  town_map.cpp
  weather.cpp
  vehicle.cpp
  world.cpp
  world_statics.cpp
  bev.cpp
  bev_images.cpp
  episode_file.cpp
  chart.cpp
  ${PROJECT_BINARY_DIR}/generated/charts_script.cpp
  progress.cpp
  rig.cpp
  yaml_keys.cpp
)
target_include_directories(dreamtown_world PUBLIC ${PROJECT_SOURCE_DIR})
# The chart script (python/dreamtown/charts.py) built into the library, so that
# the binary draws its charts wherever it is copied; re-generated when it changes.
file(READ ${PROJECT_SOURCE_DIR}/python/dreamtown/charts.py DT_CHARTS_PY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/python/dreamtown/charts.py)
configure_file(charts_script.cpp.in ${PROJECT_BINARY_DIR}/generated/charts_script.cpp @ONLY)
set_source_files_properties(chart.cpp PROPERTIES
  COMPILE_DEFINITIONS "DT_PYTHON=\"${Python3_EXECUTABLE}\"")
target_link_libraries(dreamtown_world
  PUBLIC Eigen3::Eigen PkgConfig::BULLET nlohmann_json::nlohmann_json
  PRIVATE ${OpenCV_LIBS} spdlog::spdlog yaml-cpp pugixml::pugixml)
target_include_directories(dreamtown_world SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(dreamtown_world PRIVATE PkgConfig::HDF5)
target_compile_options(dreamtown_world PRIVATE ${DT_WARNINGS})

# Sensors: headless EGL rendering. A separate target so the physics and the
# generator build and test without a GL stack.
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
add_library(dreamtown_render
  render/gl_context.cpp
  render/scene.cpp
  render/shadows.cpp
  render/renderer.cpp
  render/gl_resources.cpp
  render/camera_math.cpp
  render/look.cpp
  render/outputs.cpp
)
target_link_libraries(dreamtown_render PUBLIC dreamtown_world nlohmann_json::nlohmann_json PRIVATE PkgConfig::EPOXY yaml-cpp ${OpenCV_LIBS})
target_include_directories(dreamtown_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_render PRIVATE ${DT_WARNINGS})
