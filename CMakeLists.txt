cmake_minimum_required(VERSION 3.25)
project(grainreel VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # The engine is only useful optimised; tests run on the same build.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRAINREEL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GRAINREEL_PYTHON "Build the Python module where Python, numpy and pybind11 are found" ON)
option(GRAINREEL_NATIVE "Optimise for this CPU (-march=native)" OFF)
option(GRAINREEL_WERROR "Treat compiler warnings as errors" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(GRAINREEL_WERROR)
  add_compile_options(-Werror)
endif()
if(GRAINREEL_NATIVE)
  add_compile_options(-march=native)
endif()

# Sanitizer builds (scripts/test-sanitizers.sh), e.g. -DGRAINREEL_SANITIZE=address,undefined.
# Undefined behaviour aborts instead of printing and going on, so that it fails the test.
set(GRAINREEL_SANITIZE "" CACHE STRING "Sanitizers to build with, as for -fsanitize= (e.g. address,undefined); empty: none")
if(GRAINREEL_SANITIZE)
  add_compile_options(-fsanitize=${GRAINREEL_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${GRAINREEL_SANITIZE})
  if(GRAINREEL_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()

# Internal invariants (src/sim/Check.hpp) are checked where speed is not measured.
if(CMAKE_BUILD_TYPE STREQUAL "Debug" OR GRAINREEL_SANITIZE)
  add_compile_definitions(GRAINREEL_CHECKS)
endif()

# A missing dependency fails configure and names the Debian package to install.
macro(grainreel_require_package name debian)
  find_package(${name} CONFIG QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "${name} not found: run scripts/setup.sh (apt-get install ${debian})")
  endif()
endmacro()

grainreel_require_package(Eigen3 libeigen3-dev)
grainreel_require_package(tomlplusplus libtomlplusplus-dev)
grainreel_require_package(nlohmann_json nlohmann-json3-dev)
grainreel_require_package(CLI11 libcli11-dev)

find_package(Threads REQUIRED)

# The Python module links the same static libraries into a shared object.
if(GRAINREEL_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

add_subdirectory(render)
add_subdirectory(src/sim)
add_subdirectory(src/observe)
add_subdirectory(src/scene)
add_subdirectory(src/app)

# Python: Debian's interpreter (/usr/bin/python3), whose dist-packages hold python3-numpy,
# python3-gsd and the others, not a pyenv or venv python3 that PATH may find first.
set(GRAINREEL_PYTHON_FOUND OFF)
if(GRAINREEL_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module NumPy QUIET)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.10 CONFIG QUIET)
  endif()
  if(Python_FOUND AND pybind11_FOUND)
    set(GRAINREEL_PYTHON_FOUND ON)
    set(GRAINREEL_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
    # The interpreter's own site-packages (/usr/local/lib/python3.11/dist-packages on Debian),
    # which it searches whatever CMAKE_INSTALL_PREFIX is; -DGRAINREEL_PYTHON_SITE=... to change.
    if(NOT GRAINREEL_PYTHON_SITE)
      execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
        OUTPUT_VARIABLE GRAINREEL_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
    endif()
    add_subdirectory(python)
    message(STATUS "grainreel: Python module for ${Python_EXECUTABLE} (${Python_VERSION}), installed to ${GRAINREEL_PYTHON_SITE}")
  else()
    message(STATUS "grainreel: no Python module (needs python3-dev, python3-numpy, pybind11-dev: scripts/setup.sh)")
  endif()
endif()

if(GRAINREEL_BUILD_TESTS)
  grainreel_require_package(GTest libgtest-dev)
  enable_testing()
  add_subdirectory(tests)
endif()
