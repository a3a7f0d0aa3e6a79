cmake_minimum_required(VERSION 3.16)
project(sylva VERSION 0.1.0 LANGUAGES CXX)

# sylva is header-only: the library is an INTERFACE target. Tests, tools, examples and
# benchmarks are built only when sylva is the top-level project (or asked for).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(SYLVA_TOP_LEVEL ON)
else()
  set(SYLVA_TOP_LEVEL OFF)
endif()

option(SYLVA_BUILD_TESTS "Build sylva's tests" ${SYLVA_TOP_LEVEL})
option(SYLVA_BUILD_TOOLS "Build the sylva-* command tools" ${SYLVA_TOP_LEVEL})
option(SYLVA_BUILD_EXAMPLES "Build the numbered teaching examples" ${SYLVA_TOP_LEVEL})
option(SYLVA_BUILD_BENCH "Build the benchmarks under tests/bench" OFF)
option(SYLVA_BUILD_FUZZERS "Build libFuzzer targets (needs clang + libclang-rt-14-dev)" OFF)
option(SYLVA_SANITIZE "Build tests/tools with AddressSanitizer + UBSan" OFF)

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(SylvaDependencies)   # finds Eigen, nanoflann and the optional component deps

add_library(sylva INTERFACE)
add_library(sylva::sylva ALIAS sylva)
target_compile_features(sylva INTERFACE cxx_std_17)
target_include_directories(sylva INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(sylva INTERFACE Eigen3::Eigen nanoflann::nanoflann Threads::Threads)

# Components: each an INTERFACE target adding one optional dependency.
include(SylvaComponents)

if(SYLVA_TOP_LEVEL)
  include(SylvaInstall)
endif()

if(SYLVA_BUILD_TESTS OR SYLVA_BUILD_TOOLS OR SYLVA_BUILD_EXAMPLES OR SYLVA_BUILD_BENCH)
  include(SylvaWarnings)     # sylva_private_options(target): warnings, sanitizers
endif()
if(SYLVA_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(SYLVA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SYLVA_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(SYLVA_BUILD_BENCH)
  add_subdirectory(tests/bench)
endif()
if(SYLVA_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
