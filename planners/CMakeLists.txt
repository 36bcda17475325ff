# planners/: route search on the lane graph, OMPL motion planning, speed
# planning, trackers (issue #4). Depends on world/ only.
add_library(dreamtown_planners INTERFACE)
target_link_libraries(dreamtown_planners INTERFACE dreamtown_world)
