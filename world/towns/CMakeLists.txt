# world/towns/: where Towns come from. A style turns a seed into a road graph,
# the OpenDRIVE import turns a file into one, and the builder turns any graph
# into a lane-level Town; the catalogue resolves a user's town name to one of
# these; the town map draws a Town as a PNG.
add_library(dreamtown_towns
  town_catalog.cpp
  town_styles.cpp
  town_builder.cpp
  town_scenery.cpp
  opendrive_import.cpp
  opendrive_junctions.cpp
  town_map.cpp
)
target_link_libraries(dreamtown_towns PUBLIC dreamtown_opendrive
  PRIVATE ${OpenCV_LIBS} spdlog::spdlog)
target_include_directories(dreamtown_towns SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_towns PRIVATE ${DT_WARNINGS})
