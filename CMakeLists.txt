cmake_minimum_required(VERSION 3.22)
project(facecap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FACECAP_GUI "Build the Qt desktop application and the render module" ON)
option(FACECAP_TESTS "Build the tests" ON)
option(FACECAP_BENCH "Build the benchmarks" ON)
set(FACECAP_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined or thread")
option(FACECAP_FUZZ "Build the libFuzzer parser targets in fuzz/ (clang only; ./facecap.sh fuzz)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # base_dir makes the cache key independent of where the checkout lives, so a fresh clone (CI,
  # a second worktree) reuses objects compiled elsewhere.
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CMAKE_COMMAND}" -E env "CCACHE_BASEDIR=${CMAKE_SOURCE_DIR}"
      "${CCACHE_PROGRAM}")
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Werror)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 false positives at -O2/-O3 in inlined library code: -Wrestrict on std::string
  # concatenation (GCC PR105329) and -Wmaybe-uninitialized inside OpenMesh's property vectors.
  add_compile_options(-Wno-restrict -Wno-maybe-uninitialized)
endif()
if(FACECAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FACECAP_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation and the sanitizers for every library the targets link.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FACECAP_SANITIZE)
  add_compile_options(-fsanitize=${FACECAP_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${FACECAP_SANITIZE})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 REQUIRED)

# Where the GeoFace reference data sits by default (tests and benchmarks; FACECAP_GEOFACE_DIR
# overrides it at run time). It is read from there, never copied into the repository.
set(FACECAP_GEOFACE_DEFAULT_DIR "${CMAKE_SOURCE_DIR}/../shared/geoface")
set(FACECAP_ASSETS_DIR "${CMAKE_SOURCE_DIR}/assets")

include(cmake/facecap_helpers.cmake)

# Before any subdirectory that registers tests (tools/ checks the default head's generator).
if(FACECAP_TESTS)
  enable_testing()
endif()
add_subdirectory(src)
add_subdirectory(app)
add_subdirectory(tools)
if(FACECAP_TESTS)
  add_subdirectory(tests)
endif()
if(FACECAP_BENCH)
  add_subdirectory(bench)
endif()
if(FACECAP_FUZZ)
  add_subdirectory(fuzz)
endif()
