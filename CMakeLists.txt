cmake_minimum_required(VERSION 3.25)
project(tessera VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(TESSERA_TESTS "Build the test suite" ON)
option(TESSERA_BENCH "Build the benchmarks" OFF)
option(TESSERA_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Portable code only: SIMD is chosen at run time (Highway), never for the build host.
# Contraction is pinned off so that every build computes depth identically.
add_compile_options(-Wall -Wextra -ffp-contract=off)
if(TESSERA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(glm REQUIRED)
find_package(OpenEXR 3 REQUIRED)
find_package(Imath REQUIRED)
find_package(PNG REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(Threads REQUIRED)
find_package(hwy REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(POLYCLIPPING REQUIRED IMPORTED_TARGET polyclipping)
find_package(SDL2 REQUIRED)  # `tessera view` only: linked to the program, no module

# tessera_module(NAME DEPS...): a static library tessera_NAME from every .cpp
# in src/NAME, its public header src/NAME/NAME.h included as "NAME/NAME.h".
function(tessera_module name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/detail/*.cpp)
  if(NOT sources)  # a module whose sources have not landed yet still configures
    set(sources ${CMAKE_CURRENT_BINARY_DIR}/empty_${name}.cpp)
    file(WRITE ${sources} "")
  endif()
  add_library(tessera_${name} STATIC ${sources})
  target_include_directories(tessera_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(tessera_${name} ${ARGN})
endfunction()

# The dependency DAG of DESIGN.md, spelled out.
tessera_module(core PUBLIC glm::glm)
tessera_module(scene PUBLIC tessera_core PRIVATE nlohmann_json::nlohmann_json
               tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF TBB::tbb)
tessera_module(geometry PUBLIC tessera_core)
tessera_module(raster PUBLIC tessera_scene tessera_geometry tessera_core
               PRIVATE hwy::hwy TBB::tbb meshoptimizer::meshoptimizer)
tessera_module(visibility PUBLIC tessera_scene tessera_geometry tessera_core)
tessera_module(truth PUBLIC tessera_scene tessera_core PRIVATE embree TBB::tbb)
tessera_module(compare PUBLIC tessera_scene tessera_geometry tessera_core)
tessera_module(shade PUBLIC tessera_scene tessera_core PRIVATE TBB::tbb)
# GCC 12 -O3: the SLP vectorizer drops a double→float→double rounding that
# the A-buffer resolve relies on (src/shade/resolve.cpp RoundToFloat).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/shade/resolve.cpp PROPERTIES COMPILE_OPTIONS -fno-tree-slp-vectorize)
endif()
tessera_module(io PUBLIC tessera_core nlohmann_json::nlohmann_json
               PRIVATE OpenEXR::OpenEXR Imath::Imath PNG::PNG)
tessera_module(api PUBLIC tessera_raster tessera_visibility tessera_truth tessera_compare tessera_shade
               tessera_io tessera_scene tessera_core)

add_executable(tessera src/cli/main.cpp)
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
target_sources(tessera PRIVATE ${cli_sources})
target_link_libraries(tessera PRIVATE tessera_api CLI11::CLI11 SDL2::SDL2)

if(TESSERA_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TESSERA_BENCH)
  add_subdirectory(bench)
endif()
