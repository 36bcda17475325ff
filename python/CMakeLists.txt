# python/: the dreamtown Python package. The top layer: it may use every
# library below it. Built into build/python/dreamtown/ (the C++ extension
# _core beside the package's .py files), importable with
# PYTHONPATH=build/python and Debian's /usr/bin/python3.

# The environment's C++ half (no Python in it).
add_library(dreamtown_envcore env_core.cpp)
target_include_directories(dreamtown_envcore PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dreamtown_envcore PUBLIC dreamtown_collect dreamtown_eval)
target_compile_options(dreamtown_envcore PRIVATE ${DT_WARNINGS})

set(DT_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/dreamtown)
# NO_EXTRAS: no link-time optimisation (slow to link, and noisy) and no stripping.
pybind11_add_module(_core NO_EXTRAS module.cpp)
target_link_libraries(_core PRIVATE dreamtown_envcore dreamtown_registry)
target_compile_options(_core PRIVATE ${DT_WARNINGS})
set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${DT_PYTHON_DIR})

# The package's Python files, copied on every build so edits show up.
file(GLOB DT_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dreamtown/*.py)
set(DT_PY_COPIES)
foreach(src ${DT_PY_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${DT_PYTHON_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${DT_PYTHON_DIR}/${name}
    DEPENDS ${src} COMMENT "python/dreamtown/${name}")
  list(APPEND DT_PY_COPIES ${DT_PYTHON_DIR}/${name})
endforeach()
add_custom_target(dreamtown_python ALL DEPENDS ${DT_PY_COPIES} _core)

# pytest through ctest, with Debian's interpreter.
add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
  ${CMAKE_CURRENT_SOURCE_DIR}/tests -m "not slow")
set_tests_properties(python PROPERTIES
  ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python;DREAMTOWN=${PROJECT_BINARY_DIR}/dreamtown;OMP_WAIT_POLICY=PASSIVE"
  TIMEOUT 900)
