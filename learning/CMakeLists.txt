# learning/: MILE's world model, losses, the trainer (dreamtown_learning: datasets and
# world/ alone) and MilePolicy (dreamtown_policy: the closed-loop agent).
# The only layer that includes libtorch. Its torch-free headers (mile_config.h)
# are for the rest of the project; mile_modules.h (and the modules' headers it
# includes), mile_model.h, losses.h and the trainer's parts include torch and are
# for learning/ and its tests only. Torch is linked PRIVATE, so targets that link
# dreamtown_learning get torch's libraries but not its include paths: a TU
# outside learning/ cannot include torch by accident.
# configs/mile.yaml compiled in, so the presets need no source tree.
set(DT_MILE_YAML_FILE ${PROJECT_SOURCE_DIR}/configs/mile.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DT_MILE_YAML_FILE})
file(READ ${DT_MILE_YAML_FILE} DT_MILE_YAML)
if(DT_MILE_YAML MATCHES "\\)dt_mile_yaml\"")
  message(FATAL_ERROR "configs/mile.yaml must not contain the raw-string end )dt_mile_yaml\"")
endif()
configure_file(mile_config_yaml.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/mile_config_yaml.cpp @ONLY)

# MILE's settings (torch-free): the trainer's, the CLI's and the config fuzzer's.
add_library(dreamtown_mile_config mile_config.cpp ${CMAKE_CURRENT_BINARY_DIR}/mile_config_yaml.cpp)
target_include_directories(dreamtown_mile_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dreamtown_mile_config PRIVATE yaml-cpp)
target_compile_options(dreamtown_mile_config PRIVATE ${DT_WARNINGS})

# Torch-free parts: training sequences from a dataset (the trainer wraps the arrays
# as tensors) and the VPQ metric of future instances.
add_library(dreamtown_sequences sequences.cpp vpq.cpp)
target_link_libraries(dreamtown_sequences PUBLIC dreamtown_dataset PRIVATE ${OpenCV_LIBS} Threads::Threads)
target_include_directories(dreamtown_sequences SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_sequences PRIVATE ${DT_WARNINGS})

# The sanitizer build (DT_SANITIZE, `make sanitize`) stops here: it tests the
# torch-free code, and libtorch is neither instrumented nor quick to compile.
if(DT_SANITIZE)
  return()
endif()

find_package(Torch REQUIRED)

add_library(dreamtown_learning
  backbone.cpp
  lift_splat.cpp
  encoder.cpp
  transition.cpp
  decoder.cpp
  policy.cpp
  mile_model.cpp
  losses.cpp
  autocast.cpp
  checkpoint.cpp
  model_export.cpp
  train_pictures.cpp
  train_curves.cpp
  trainer.cpp
  distributed.cpp
  run_model.cpp
  tensors.cpp
  bev_eval.cpp
  perfect_lift.cpp
  bench_learning.cpp
)
target_link_libraries(dreamtown_learning PUBLIC dreamtown_mile_config dreamtown_sequences dreamtown_world
  PRIVATE yaml-cpp ${TORCH_LIBRARIES} ${OpenCV_LIBS} spdlog::spdlog)
target_include_directories(dreamtown_learning SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_learning PRIVATE ${DT_WARNINGS})
# torch/torch.h costs about 30 s a TU: parse it once, in a target with torch's
# flags alone (GCC rejects a PCH built with a definition the TU lacks, and
# rebuilds it whenever a target's own flags change). The torch-free sources skip it.
add_library(dreamtown_torch_pch OBJECT torch_pch.cpp)
target_link_libraries(dreamtown_torch_pch PRIVATE ${TORCH_LIBRARIES})
target_compile_options(dreamtown_torch_pch PRIVATE ${DT_WARNINGS})
target_precompile_headers(dreamtown_torch_pch PRIVATE <torch/torch.h>)
target_precompile_headers(dreamtown_learning REUSE_FROM dreamtown_torch_pch)

# The closed-loop driver: a trained run as an Agent with its cameras. The only
# part of learning/ that needs the agents, the planners' routes and the renderer.
add_library(dreamtown_policy mile_policy.cpp)
target_link_libraries(dreamtown_policy PUBLIC dreamtown_learning dreamtown_agents
  PRIVATE dreamtown_render ${TORCH_LIBRARIES} spdlog::spdlog)
target_include_directories(dreamtown_policy SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_compile_options(dreamtown_policy PRIVATE ${DT_WARNINGS})
target_precompile_headers(dreamtown_policy REUSE_FROM dreamtown_torch_pch)
