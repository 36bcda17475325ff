find_package(MPI REQUIRED COMPONENTS CXX)  # mpirun -np K dreamtown collect
add_executable(dreamtown main.cpp commands.cpp render_commands.cpp learning_commands.cpp mpi.cpp)
target_link_libraries(dreamtown PRIVATE MPI::MPI_CXX)
target_link_libraries(dreamtown PRIVATE dreamtown_learning dreamtown_policy dreamtown_collect dreamtown_eval dreamtown_planners dreamtown_bench dreamtown_render spdlog::spdlog nlohmann_json::nlohmann_json)
if(TARGET CLI11::CLI11)
  target_link_libraries(dreamtown PRIVATE CLI11::CLI11)
endif()
target_compile_options(dreamtown PRIVATE ${DT_WARNINGS})
# The binary lives at build/dreamtown, as CLI.md and the README say.
set_target_properties(dreamtown PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
