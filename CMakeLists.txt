cmake_minimum_required(VERSION 3.25)
project(relia VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 false positive on "literal" + std::string (GCC bug 105329).
  add_compile_options(-Wno-restrict)
endif()
# Off: the binary runs on any x86-64 and picks its matrix kernels by CPU at load
# time (model/include/relia/model/kernels.hpp). On: the whole build for this
# machine's CPU only, e.g. for a source build that never moves.
option(RELIA_NATIVE "Compile for this machine's CPU (-march=native)" OFF)
if(RELIA_NATIVE)
  add_compile_options(-march=native)
endif()
option(RELIA_WERROR "Treat warnings as errors" OFF)
if(RELIA_WERROR)
  add_compile_options(-Werror)
endif()

# Fuzzing builds (clang only): every library instrumented for libFuzzer with
# address and undefined-behaviour sanitizers; tests/fuzz then builds the
# libFuzzer programs. See README, "Fuzzing".
option(RELIA_FUZZ "Build the fuzz targets as libFuzzer programs (needs clang)" OFF)
if(RELIA_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# libzip's CMake config in Debian 12 needs the zipcmp tools; pkg-config does not.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
# The trainer (train/) is optional: built when libtorch is installed, with
# gloo's headers for c10d's data-parallel training (Debian: libgloo-dev).
find_package(Torch QUIET)
find_path(GLOO_INCLUDE_DIR gloo/config.h)
if(Torch_FOUND AND NOT GLOO_INCLUDE_DIR)
  message(WARNING "libtorch is installed but not libgloo-dev: the trainer (relia train) is not built")
endif()

# One library per folder: its sources, and its include/ as the public headers.
function(relia_add_library name)
  add_library(${name} ${ARGN})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
endfunction()

# Dependencies point one way (README, "Layout"):
# core <- model, drivers <- replay <- data, eval, train; model, drivers <-
# outputs <- daemon <- tools/relia.
add_subdirectory(core)
add_subdirectory(model)
add_subdirectory(drivers)
add_subdirectory(replay)
add_subdirectory(data)
add_subdirectory(eval)
if(Torch_FOUND AND GLOO_INCLUDE_DIR)
  add_subdirectory(train)
endif()
add_subdirectory(outputs)
add_subdirectory(daemon)
add_subdirectory(tools/relia)
add_subdirectory(python)
add_subdirectory(systemd)
add_subdirectory(packaging)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
