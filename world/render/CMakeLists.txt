# world/render/: headless EGL cameras. A library of its own so that the
# physics and the towns build and test without a GL stack.
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
add_library(dreamtown_render
  gl_context.cpp
  scene.cpp
  shadows.cpp
  renderer.cpp
  renderer_readback.cpp
  gl_resources.cpp
  camera_math.cpp
  look.cpp
  outputs.cpp
)
target_link_libraries(dreamtown_render PUBLIC dreamtown_world nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::EPOXY yaml-cpp ${OpenCV_LIBS})
target_include_directories(dreamtown_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(dreamtown_render PRIVATE ${DT_WARNINGS})
