# hv: out-of-core 3D video editing (GPL-3.0-or-later). See README.md and docs/.
cmake_minimum_required(VERSION 3.22)
project(hv VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HV_BUILD_TESTS "Build the tests in tests/" ON)
option(HV_BUILD_BENCH "Build the benchmarks in bench/" ON)
# libFuzzer harnesses (tests/fuzz/libfuzzer): clang only; every hv source is then built
# with ASan + UBSan and libFuzzer's coverage. scripts/fuzz.sh configures build-fuzz so.
option(HV_LIBFUZZER "Build the libFuzzer harnesses instead of the tests and benchmarks" OFF)
if(HV_LIBFUZZER)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HV_LIBFUZZER needs clang (CXX=clang++)")
  endif()
  set(HV_BUILD_TESTS OFF)
  set(HV_BUILD_BENCH OFF)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_program(HV_CCACHE ccache)
if(HV_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${HV_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(hv_dependencies)

# Warning bundle shared by every hv target.
add_library(hv_warnings INTERFACE)
target_compile_options(hv_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror=unused-result)  # Status is [[nodiscard]]

# One library per stage; data flows ingest -> store -> ops -> render, jobs/ orchestrates.
add_subdirectory(store)
add_subdirectory(ingest)
add_subdirectory(ops)
add_subdirectory(render)
add_subdirectory(jobs)

# Install (docs/farm.md, "Installing on farm nodes"): PREFIX/bin/hv, its libraries in
# PREFIX/lib (CMAKE_INSTALL_LIBDIR) and its plugins in PREFIX/lib/hv (where hv looks), each
# finding the others by a RUNPATH relative to itself, so the tree can be copied anywhere.
include(GNUInstallDirs)
set(_hv_libs hv_base hv_model hv_image hv_spatial hv_store hv_system hv_ingest hv_ops hv_render hv_jobs hv_serve)
set(_hv_plugins hv_image_oiio hv_vdb)
set_target_properties(hv PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set_target_properties(${_hv_libs} PROPERTIES INSTALL_RPATH "$ORIGIN")
set_target_properties(${_hv_plugins} PROPERTIES INSTALL_RPATH "$ORIGIN/../../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS hv RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${_hv_libs} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS ${_hv_plugins} LIBRARY DESTINATION lib/hv)  # store/base/plugin.cpp: BIN/../lib/hv
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} PATTERN "images" EXCLUDE)
install(FILES README.md COPYING DESTINATION ${CMAKE_INSTALL_DOCDIR})

if(HV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HV_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HV_LIBFUZZER)
  add_subdirectory(tests/fuzz/libfuzzer)
endif()
