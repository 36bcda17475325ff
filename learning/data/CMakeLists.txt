# learning/data/: the torch-free parts: training sequences from a dataset (the
# trainer wraps the arrays as tensors) and the VPQ metric of future instances.
add_library(dreamtown_sequences sequences.cpp vpq.cpp)
target_link_libraries(dreamtown_sequences PUBLIC dreamtown_dataset PRIVATE ${OpenCV_LIBS} Threads::Threads)
target_include_directories(dreamtown_sequences SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_sequences PRIVATE ${DT_WARNINGS})
