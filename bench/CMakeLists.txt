# Each bench/NAME.cpp is a benchmark executable bench_NAME (not a test:
# timings are reported in docs/performance.md, never asserted).
# bench/support/ holds what several benchmarks share (the relaxed system).
add_library(grainwave_bench_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/relaxed_system.cpp)
target_link_libraries(grainwave_bench_support PUBLIC grainwave_core PRIVATE grainwave_warnings)
target_include_directories(grainwave_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB GRAINWAVE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${GRAINWAVE_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE grainwave_core grainwave_bench_support grainwave_warnings)
endforeach()
