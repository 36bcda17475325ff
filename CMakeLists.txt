cmake_minimum_required(VERSION 3.22)
project(dreamtown VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every library also goes into the Python extension (a shared object).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_program(CCACHE ccache)
if(CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE})
endif()

# Warnings on for our code only (third-party headers are included as SYSTEM).
set(DT_WARNINGS -Wall -Wextra)

find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(spdlog REQUIRED)
find_package(pugixml REQUIRED)  # OpenDRIVE maps
find_package(CLI11 CONFIG QUIET)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)  # SHA-256 of dataset files
# HDF5 through pkg-config: FindHDF5 needs the C language enabled.
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
# The Python package: Debian's interpreter, whatever python3 is first on PATH
# (it must see Debian's numpy, torch and pytest), and Debian's pybind11.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the interpreter the Python package is built for")
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
find_package(pybind11 CONFIG REQUIRED)

add_compile_definitions(DT_VERSION="${PROJECT_VERSION}")

# `make sanitize`: the torch-free libraries and their tests built with
# AddressSanitizer, UndefinedBehaviorSanitizer and LeakSanitizer, plus the
# libFuzzer targets of tests/fuzz/ (clang only). No app, no Python, no libtorch.
option(DT_SANITIZE "ASan + UBSan + LSan build of the torch-free tests and the fuzzers (clang)" OFF)
if(DT_SANITIZE)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DT_SANITIZE needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # fuzzer-no-link: coverage for libFuzzer in every library, its main only in the fuzzers.
  add_compile_options(-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined
                      -fno-sanitize-recover=all -fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=address,undefined)
endif()

enable_testing()

# Layers, dependencies pointing down only; one library a folder, each folder's
# CMakeLists.txt adds its sub-folders in order (docs/architecture.md):
#   world <- planners <- agents <- learning <- eval <- bench <- app <- python
add_subdirectory(world)
add_subdirectory(planners)
add_subdirectory(agents)
add_subdirectory(learning)
add_subdirectory(eval)
add_subdirectory(bench)
if(NOT DT_SANITIZE)
  add_subdirectory(app)
  add_subdirectory(python)
endif()
add_subdirectory(tests)
