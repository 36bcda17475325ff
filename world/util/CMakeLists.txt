# world/util/: what every layer uses and that knows nothing of a town: the
# input error, files written atomically, JSON and YAML field readers,
# progress lines and charts.
add_library(dreamtown_util
  io.cpp
  state_io.cpp
  yaml_keys.cpp
  progress.cpp
  chart.cpp
  ${PROJECT_BINARY_DIR}/generated/charts_script.cpp
)
target_include_directories(dreamtown_util PUBLIC ${PROJECT_SOURCE_DIR})
# The chart script (python/dreamtown/charts.py) built into the library, so that
# the binary draws its charts wherever it is copied; re-generated when it changes.
file(READ ${PROJECT_SOURCE_DIR}/python/dreamtown/charts.py DT_CHARTS_PY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/python/dreamtown/charts.py)
configure_file(charts_script.cpp.in ${PROJECT_BINARY_DIR}/generated/charts_script.cpp @ONLY)
set_source_files_properties(chart.cpp PROPERTIES
  COMPILE_DEFINITIONS "DT_PYTHON=\"${Python3_EXECUTABLE}\"")
target_link_libraries(dreamtown_util PUBLIC nlohmann_json::nlohmann_json
  PRIVATE spdlog::spdlog yaml-cpp)
target_compile_options(dreamtown_util PRIVATE ${DT_WARNINGS})
