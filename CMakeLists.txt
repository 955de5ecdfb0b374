cmake_minimum_required(VERSION 3.25)
project(robian_workbench VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Supervision and experiment workbench for on-line learning of robot balance")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ROBIAN_BUILD_GUI "Build the Qt 6 + Qwt workbench (widgets/, app/)" ON)
option(ROBIAN_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ROBIAN_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(ROBIAN_NATIVE "Tune the numerical code for this machine's CPU (-march=native)" ON)

add_library(robian_warnings INTERFACE)
target_compile_options(robian_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                 -Wno-sign-conversion)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false positives inside Eigen's AVX-512 kernels
  target_compile_options(robian_warnings INTERFACE -Wno-maybe-uninitialized)
endif()

# The sanitizer tree (scripts/sanitizers.sh): every target with AddressSanitizer and
# UndefinedBehaviorSanitizer, and with clang the libFuzzer targets of tests/fuzz/.
option(ROBIAN_SANITIZE "build every target with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ROBIAN_FUZZERS "build the libFuzzer targets (needs clang and ROBIAN_SANITIZE)" OFF)
if(ROBIAN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(ROBIAN_SANITIZED=1)  # what measures throughput knows it runs 2-3x slower
  if(ROBIAN_FUZZERS)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      message(FATAL_ERROR "ROBIAN_FUZZERS needs clang (CMAKE_CXX_COMPILER=clang++)")
    endif()
    add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for the fuzzers, in every library
  endif()
endif()
# For every target at once: Eigen's objects differ in alignment and vector width with the
# instruction set, so one piece built for the native CPU beside one that is not is undefined
# behaviour (a crash inside Eigen, seen when the reference controllers lost the flag).
if(ROBIAN_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.0 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET GLOBAL ode>=0.16)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET GLOBAL libsodium)
# The reflex reference's convex programme (reference/dense_qp.cc): Debian's coinor-libipopt-dev.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET GLOBAL ipopt>=3.11)

include(GNUInstallDirs)
include(layers)
# Private libraries the install carries itself (a Qwt built for Qt 6 where the distribution has none).
set(ROBIAN_PRIVATE_LIBDIR lib/robian)

# The layers, bottom first (docs/architecture.md): each folder a piece, each piece a target.
add_subdirectory(base)
add_subdirectory(engine)
add_subdirectory(telemetry)
add_subdirectory(plant)
add_subdirectory(reference)
add_subdirectory(runtime)

if(ROBIAN_BUILD_GUI)
  find_package(Qt6 6.2 REQUIRED COMPONENTS Core Gui Widgets Svg Test)
  find_package(Qwt 6.2 REQUIRED)
  add_subdirectory(widgets)
endif()

add_subdirectory(app)

if(ROBIAN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# The build tree is laid out like an install for the tools' resource rule (app/support/install_paths.h):
# build/app/robian finds build/share/robian, a link to the sources' resources/.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/resources ${PROJECT_BINARY_DIR}/share/robian SYMBOLIC)

include(packaging)

if(ROBIAN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
