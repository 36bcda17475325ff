# learning/model/: MILE's modules (image backbone, lift-splat, encoder, RSSM
# transition, decoders, policy head) and the model that joins them.
add_library(dreamtown_model
  backbone.cpp
  lift_splat.cpp
  encoder.cpp
  transition.cpp
  decoder.cpp
  policy.cpp
  mile_model.cpp
)
target_link_libraries(dreamtown_model PUBLIC dreamtown_mile_config dreamtown_sequences dreamtown_world
  PRIVATE ${TORCH_LIBRARIES})
target_include_directories(dreamtown_model SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_compile_options(dreamtown_model PRIVATE ${DT_WARNINGS})
target_precompile_headers(dreamtown_model REUSE_FROM dreamtown_torch_pch)
