# learning/: dataset sampler, MILE model, losses, trainer (issue #6). The only
# layer that includes libtorch.
add_library(dreamtown_learning INTERFACE)
target_link_libraries(dreamtown_learning INTERFACE dreamtown_agents)
