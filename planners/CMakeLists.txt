# planners/: route search on the lane graph (OMPL motion planning, speed
# planning and trackers come with the experts, issue #4). Depends on world/.
find_package(ompl CONFIG REQUIRED)
add_library(dreamtown_planners route.cpp route_view.cpp speed.cpp tracker.cpp motion.cpp)
target_link_libraries(dreamtown_planners PUBLIC dreamtown_world PRIVATE ${OMPL_LIBRARIES})
target_include_directories(dreamtown_planners SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_compile_options(dreamtown_planners PRIVATE ${DT_WARNINGS})
