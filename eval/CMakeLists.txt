# eval/: infraction monitors, leaderboard metrics, suites, reports (issue #4, #7).
add_library(dreamtown_eval INTERFACE)
target_link_libraries(dreamtown_eval INTERFACE dreamtown_learning)
