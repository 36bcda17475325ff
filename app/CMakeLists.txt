find_package(MPI REQUIRED COMPONENTS CXX)  # mpirun -np K dreamtown collect

add_subdirectory(bridge)

add_executable(dreamtown main.cpp commands.cpp render_commands.cpp learning_commands.cpp mpi.cpp python_run.cpp)
target_link_libraries(dreamtown PRIVATE MPI::MPI_CXX)
# `eval --agent python:...` embeds the interpreter (app/bridge/).
target_link_libraries(dreamtown PRIVATE dreamtown_bridge pybind11::embed)
set_target_properties(dreamtown PROPERTIES CXX_VISIBILITY_PRESET hidden)
target_link_libraries(dreamtown PRIVATE dreamtown_learning dreamtown_policy dreamtown_collect dreamtown_eval dreamtown_planners dreamtown_bench dreamtown_render spdlog::spdlog nlohmann_json::nlohmann_json)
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
