# Each bench/NAME.cpp is a benchmark executable bench_NAME (not a test:
# timings are reported in docs/performance.md, never asserted).
file(GLOB GRAINWAVE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${GRAINWAVE_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE grainwave_core grainwave_warnings)
endforeach()
