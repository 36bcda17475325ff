# learning/: dataset sampler, MILE model, losses, trainer (issue #6). The only
# layer that includes libtorch.
add_library(dreamtown_learning INTERFACE)
target_link_libraries(dreamtown_learning INTERFACE dreamtown_agents)

# Training sequences from a dataset: torch-free (the trainer wraps the arrays as tensors).
add_library(dreamtown_sequences sequences.cpp)
target_link_libraries(dreamtown_sequences PUBLIC dreamtown_collect PRIVATE ${OpenCV_LIBS} Threads::Threads)
target_include_directories(dreamtown_sequences SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_sequences PRIVATE ${DT_WARNINGS})
