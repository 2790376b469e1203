# Google Benchmark binaries, one per module measured: bench/<module>_bench.cpp.
# bench/detail/common.cpp (workload cache, run mode, Stats → counters, the
# frame loop RunFrames, peak-RSS probes, Main) is linked into every binary.
find_package(benchmark REQUIRED)
add_library(tessera_bench_common STATIC ${CMAKE_CURRENT_SOURCE_DIR}/detail/common.cpp)
target_include_directories(tessera_bench_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_bench_common PUBLIC tessera_api benchmark::benchmark)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tessera_bench_common)
endforeach()

# The peers benchmark also drives Mesa llvmpipe through EGL's surfaceless
# platform and OpenGL (Debian: libegl-dev, libopengl-dev, libgl-dev for
# GL/glcorearb.h, libegl-mesa0 + libgl1-mesa-dri at run time). Without them it
# still builds, with the tessera and Embree cases only.
pkg_check_modules(PEER_GL IMPORTED_TARGET egl opengl)
find_path(PEER_GLCOREARB_DIR GL/glcorearb.h)
if(PEER_GL_FOUND AND PEER_GLCOREARB_DIR)
  target_sources(peers_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/detail/llvmpipe.cpp)
  target_include_directories(peers_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(peers_bench PRIVATE PkgConfig::PEER_GL)
  target_compile_definitions(peers_bench PRIVATE TESSERA_HAVE_LLVMPIPE=1)
else()
  message(STATUS "peers_bench: EGL/OpenGL (egl.pc, opengl.pc, GL/glcorearb.h) not found; "
                 "the llvmpipe benchmark is skipped")
  target_compile_definitions(peers_bench PRIVATE TESSERA_HAVE_LLVMPIPE=0)
endif()
