# One test binary per module from tests/<module>/*_test.cpp (label "fast") and
# one from *_slowtest.cpp (label "slow": large scenes, Embree at 1080p). The
# sanitizer run executes the fast label.
find_package(GTest REQUIRED)
include(GoogleTest)

set(TESSERA_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)

function(tessera_tests module kind label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_${kind}.cpp)
  if(NOT sources)
    return()
  endif()
  set(target tessera_${module}_${kind}s)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE tessera_api GTest::gtest_main)
  if(module STREQUAL "geometry")  # Clipper is the oracle of the polygon set operations
    target_link_libraries(${target} PRIVATE PkgConfig::POLYCLIPPING)
  endif()
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE
    TESSERA_TEST_DATA="${TESSERA_TEST_DATA}"
    TESSERA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Only the command-line tests run the program itself.
  if(module STREQUAL "cli")
    target_compile_definitions(${target} PRIVATE TESSERA_BINARY="$<TARGET_FILE:tessera>")
    add_dependencies(${target} tessera)
    target_link_libraries(${target} PRIVATE PNG::PNG)  # reads the viewer's screenshots
    # The viewer's display conversion, tested on its own (no window).
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/view_canvas.cpp)
    target_link_libraries(${target} PRIVATE TBB::tbb)
  endif()
  gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(module core scene geometry raster visibility truth compare shade io api cli)
  tessera_tests(${module} test fast)
  tessera_tests(${module} slowtest slow)
endforeach()

# The large-mesh tests (terrain_134m: a 2.5 GB PLY in the build directory and
# several GB of memory) are opt-in: label "large", built only with
# -DTESSERA_LARGE_TESTS=ON, run by ./tools/test --large, never by CI.
option(TESSERA_LARGE_TESTS "Build the opt-in large-mesh tests (terrain_134m)" OFF)
if(TESSERA_LARGE_TESTS)
  tessera_tests(large test large)
  target_compile_definitions(tessera_large_tests PRIVATE
    TESSERA_LARGE_DIR="${CMAKE_BINARY_DIR}/large")
endif()
