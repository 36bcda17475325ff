# python/: the dreamtown Python package, built into build/python/dreamtown/
# (the C++ extension _core beside the package's .py files), importable with
# PYTHONPATH=build/python and Debian's /usr/bin/python3.
#
# The top layer (docs/architecture.md): the extension module over
# app/bridge/, which it shares with the CLI.

set(DT_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/dreamtown)
# NO_EXTRAS: no link-time optimisation (slow to link, and noisy) and no stripping.
pybind11_add_module(_core NO_EXTRAS module.cpp sequences_binding.cpp
  vector_binding.cpp)
target_link_libraries(_core PRIVATE dreamtown_bridge dreamtown_learning)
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

# `pip install .` into a scratch venv, from this build tree (nothing compiled twice).
add_test(NAME python_wheel COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/wheel_test.sh
  ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${Python3_EXECUTABLE})
set_tests_properties(python_wheel PROPERTIES LABELS python TIMEOUT 600
  ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
