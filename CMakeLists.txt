cmake_minimum_required(VERSION 3.25)
project(fluidbed VERSION 0.1.0 LANGUAGES CXX)

# Dependency direction (STYLE.md §1): components <- engine <- systems <- scenarios <- CLI.
# Each layer is a target; a target links only the layers below it, so an include that points the
# wrong way fails to build.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FB_NATIVE "Tune for this machine's CPU (-march=native); off for shipped binaries" OFF)
option(FB_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FB_WERROR "Treat warnings as errors" OFF)

find_package(TBB CONFIG REQUIRED)
find_package(Eigen3 3.4 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(doctest CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)

add_library(fb_options INTERFACE)
target_compile_options(fb_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion)
# No errno from the math functions: nothing reads it, and with it every sqrt carries a branch to a
# library call for negative arguments inside the contact loops. Results are unchanged (IEEE sqrt).
target_compile_options(fb_options INTERFACE -fno-math-errno)
# No fused multiply-add unless written: the AVX-512 contact kernel (systems/dem/contacts_avx512.cpp)
# is bit-identical to the scalar loop only if neither contracts a*b+c, and a -march=native build
# then gives the same numbers as the baseline one.
target_compile_options(fb_options INTERFACE -ffp-contract=off)
if(FB_WERROR)
  target_compile_options(fb_options INTERFACE -Werror)
endif()
if(FB_NATIVE)
  target_compile_options(fb_options INTERFACE -march=native)
endif()
if(FB_SANITIZE)
  # UBSan's vptr check trips inside oneTBB's flow-graph headers (STYLE.md, tooling facts).
  target_compile_options(fb_options INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr
                         -fno-omit-frame-pointer)
  target_link_options(fb_options INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr)
endif()

add_subdirectory(components)
add_subdirectory(engine)
add_subdirectory(systems)
add_subdirectory(scenarios)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
