# python/: the dreamtown Python package, built into build/python/dreamtown/
# (the C++ extension _core beside the package's .py files), importable with
# PYTHONPATH=build/python and Debian's /usr/bin/python3.
#
# Two layers (docs/architecture.md): python/bridge/ (the environment's C++
# half, numpy conversions, Python objects as agents of the Episode loop),
# below app/ because `eval --agent python:...` embeds it; and python/ itself,
# the extension module, the top layer.

add_library(dreamtown_pybridge bridge/env_core.cpp bridge/convert.cpp bridge/python_agent.cpp)
target_include_directories(dreamtown_pybridge PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dreamtown_pybridge PUBLIC dreamtown_collect dreamtown_eval pybind11::pybind11)
# pybind11's types are hidden in the extension; code holding them must be too.
set_target_properties(dreamtown_pybridge PROPERTIES CXX_VISIBILITY_PRESET hidden)
target_compile_options(dreamtown_pybridge PRIVATE ${DT_WARNINGS})

set(DT_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/dreamtown)
# NO_EXTRAS: no link-time optimisation (slow to link, and noisy) and no stripping.
pybind11_add_module(_core NO_EXTRAS module.cpp sequences_binding.cpp)
target_link_libraries(_core PRIVATE dreamtown_pybridge dreamtown_registry dreamtown_evalrun
  dreamtown_learning)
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

# pytest through ctest, with Debian's interpreter: one test per file, so that
# ctest -j runs them beside each other and the C++ tests.
file(GLOB DT_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
foreach(t ${DT_PY_TESTS})
  get_filename_component(name ${t} NAME_WE)
  string(REPLACE "test_" "python_" test_name ${name})
  add_test(NAME ${test_name} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
  set_tests_properties(${test_name} PROPERTIES
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python;DREAMTOWN=${PROJECT_BINARY_DIR}/dreamtown;OMP_WAIT_POLICY=PASSIVE"
    LABELS python TIMEOUT 900)
endforeach()
