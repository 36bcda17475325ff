find_package(MPI REQUIRED COMPONENTS CXX)  # mpirun -np K dreamtown collect

# The registries `list` prints, shared with the Python package (app/registry.h).
add_library(dreamtown_registry registry.cpp)
target_link_libraries(dreamtown_registry PUBLIC nlohmann_json::nlohmann_json
  PRIVATE dreamtown_eval dreamtown_learning)
target_compile_options(dreamtown_registry PRIVATE ${DT_WARNINGS})

# One evaluation run (eval's and dreamtown.evaluate's): the agents over a
# suite, the summary and the files of --out.
add_library(dreamtown_evalrun eval_run.cpp)
target_link_libraries(dreamtown_evalrun PUBLIC dreamtown_eval nlohmann_json::nlohmann_json
  PRIVATE dreamtown_policy spdlog::spdlog)
target_compile_options(dreamtown_evalrun PRIVATE ${DT_WARNINGS})

add_executable(dreamtown main.cpp commands.cpp render_commands.cpp learning_commands.cpp mpi.cpp python_run.cpp)
target_link_libraries(dreamtown PRIVATE MPI::MPI_CXX)
# `eval --agent python:...` embeds the interpreter (python/bridge/).
target_link_libraries(dreamtown PRIVATE dreamtown_pybridge pybind11::embed)
set_target_properties(dreamtown PROPERTIES CXX_VISIBILITY_PRESET hidden)
target_link_libraries(dreamtown PRIVATE dreamtown_evalrun dreamtown_registry dreamtown_learning dreamtown_policy dreamtown_collect dreamtown_eval dreamtown_planners dreamtown_bench dreamtown_render spdlog::spdlog nlohmann_json::nlohmann_json)
if(TARGET CLI11::CLI11)
  target_link_libraries(dreamtown PRIVATE CLI11::CLI11)
endif()
target_compile_options(dreamtown PRIVATE ${DT_WARNINGS})
# `bench python` runs the package with the interpreter it is built for.
target_compile_definitions(dreamtown PRIVATE DT_PYTHON3="${Python3_EXECUTABLE}")
# The demo scores the reference model the repository ships (models/).
target_compile_definitions(dreamtown PRIVATE DT_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
# The binary lives at build/dreamtown, as CLI.md and the README say.
set_target_properties(dreamtown PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
