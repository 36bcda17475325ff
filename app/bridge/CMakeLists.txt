# app/bridge/: what the CLI and the Python extension share, below both: the
# Env core (N cars in one Episode), numpy conversions, Python objects as
# agents of the Episode loop (`eval --agent python:...`), the registries
# `list` prints, and one evaluation run (eval's and dreamtown.evaluate's).
# pybind11's headers, no libpython: the extension and the CLI bring their own.
add_library(dreamtown_bridge env_core.cpp vector_core.cpp convert.cpp python_agent.cpp python_world_model.cpp
  registry.cpp eval_run.cpp)
target_include_directories(dreamtown_bridge PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dreamtown_bridge
  PUBLIC dreamtown_collect dreamtown_eval pybind11::pybind11 nlohmann_json::nlohmann_json
  PRIVATE dreamtown_policy dreamtown_learning spdlog::spdlog)
# pybind11's types are hidden in the extension; code holding them must be too.
set_target_properties(dreamtown_bridge PROPERTIES CXX_VISIBILITY_PRESET hidden)
target_compile_options(dreamtown_bridge PRIVATE ${DT_WARNINGS})
