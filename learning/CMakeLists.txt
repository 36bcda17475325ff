# learning/: one library a folder (docs/architecture.md), from the bottom up:
#   config/     MILE's settings and presets (torch-free)
#   data/       training windows from a dataset, the VPQ metric (torch-free)
#   model/      MILE's modules and the model (torch)
#   (this one)  losses, the trainer, checkpoints, BEV evaluation (datasets and
#               world/ alone: no renderer, planners or agents)
#   agent/      MilePolicy, a trained run as a closed-loop Agent
# The only layer that includes libtorch. Its torch-free headers (config/) are
# for the rest of the project; model/, losses.h and the trainer's parts include
# torch and are for learning/ and its tests only. Torch is linked PRIVATE, so targets that link
# dreamtown_learning get torch's libraries but not its include paths: a TU
# outside learning/ cannot include torch by accident.
add_subdirectory(config)
add_subdirectory(data)

# The sanitizer build (DT_SANITIZE, `make sanitize`) stops here: it tests the
# torch-free code, and libtorch is neither instrumented nor quick to compile.
if(DT_SANITIZE)
  return()
endif()

find_package(Torch REQUIRED)

add_library(dreamtown_learning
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
target_link_libraries(dreamtown_learning PUBLIC dreamtown_model dreamtown_mile_config dreamtown_sequences dreamtown_world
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

add_subdirectory(model)

add_subdirectory(agent)
