# eval/: leaderboard arithmetic, suites, the benchmark runner, reports, videos and
# the closed-loop BEV IoU. Depends on agents/ and below; learned agents come in
# through LearnedAgents (evaluate.h), so eval/ links no libtorch.
add_library(dreamtown_eval leaderboard.cpp stats.cpp compare.cpp leaderboard_export.cpp suites.cpp evaluate.cpp summaries.cpp video.cpp bev_iou.cpp imagine.cpp imagine_vpq.cpp imagine_baselines.cpp)
target_link_libraries(dreamtown_eval PUBLIC dreamtown_agents dreamtown_world dreamtown_sequences nlohmann_json::nlohmann_json)
target_link_libraries(dreamtown_eval PRIVATE yaml-cpp dreamtown_render ${OpenCV_LIBS} spdlog::spdlog)
target_include_directories(dreamtown_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_eval PRIVATE ${DT_WARNINGS})
