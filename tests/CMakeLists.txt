# One Catch2 executable; every TEST_CASE becomes a ctest test.  Tags:
# [unit] kernels and invariants, [physics] closed forms and cross-checks,
# [regression] stored references, [slow] full-size paper runs (label "slow",
# excluded from the default suite: run them with `ctest -L slow`).
find_package(Catch2 2 REQUIRED)
include(Catch)
# tests/AREA/test_*.cpp mirror src/AREA; shared fixtures live in tests/support.
file(GLOB_RECURSE GRAINWAVE_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
add_executable(grainwave_tests ${GRAINWAVE_TEST_SOURCES})
target_include_directories(grainwave_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grainwave_tests PRIVATE grainwave_core grainwave_warnings Catch2::Catch2)
target_compile_definitions(grainwave_tests PRIVATE
  GRAINWAVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GRAINWAVE_CLI="$<TARGET_FILE:grainwave>")
add_dependencies(grainwave_tests grainwave)
catch_discover_tests(grainwave_tests TEST_SPEC "~[slow]" WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
catch_discover_tests(grainwave_tests TEST_SPEC "[slow]" TEST_PREFIX "slow: "
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROPERTIES LABELS slow)
# The layout rules of docs/ARCHITECTURE.md (file and function lengths, the
# dependencies between areas, only io writes files).
add_test(NAME "layout: file and function limits, area dependencies" COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-layout.sh)
