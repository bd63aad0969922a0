# One Catch2 executable; every TEST_CASE becomes a ctest test.  Tags:
# [unit] kernels and invariants, [physics] closed forms and cross-checks,
# [regression] stored references, [slow] full-size paper runs (label "slow",
# excluded from the default suite: run them with `ctest -L slow`).
find_package(Catch2 2 REQUIRED)
include(Catch)
# tests/AREA/test_*.cpp mirror src/AREA; shared fixtures live in tests/support.
# (main.cpp by name: a recursive glob of it would also take tests/install/consumer/main.cpp.)
file(GLOB_RECURSE GRAINWAVE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
add_executable(grainwave_tests ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${GRAINWAVE_TEST_SOURCES})
target_include_directories(grainwave_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# HDF5 for the tests that write damaged files with the C library directly.
target_link_libraries(grainwave_tests PRIVATE grainwave_core grainwave_warnings Catch2::Catch2 PkgConfig::GRAINWAVE_HDF5)
target_compile_definitions(grainwave_tests PRIVATE
  GRAINWAVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GRAINWAVE_CLI="$<TARGET_FILE:grainwave>")
add_dependencies(grainwave_tests grainwave)
# The man page the CLI tests read ("" when help2man is missing).
if(TARGET grainwave_man)
  add_dependencies(grainwave_tests grainwave_man)
  target_compile_definitions(grainwave_tests PRIVATE GRAINWAVE_MAN_PAGE="${PROJECT_BINARY_DIR}/grainwave.1")
else()
  target_compile_definitions(grainwave_tests PRIVATE GRAINWAVE_MAN_PAGE="")
endif()
catch_discover_tests(grainwave_tests TEST_SPEC "~[slow]" WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
catch_discover_tests(grainwave_tests TEST_SPEC "[slow]" TEST_PREFIX "slow: "
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROPERTIES LABELS slow)
# The layout rules of docs/ARCHITECTURE.md (file and function lengths, the
# dependencies between areas, only io writes files).
add_test(NAME "layout: file and function limits, area dependencies" COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-layout.sh)
# The installed package: cmake --install into a temporary prefix, then a
# find_package(grainwave) project and a pkg-config build of the same
# main.cpp (tests/install/consumer) compile, link and run.  Not in the
# sanitizer build: its library needs the sanitizer runtime in every program
# that links it.
if(NOT GRAINWAVE_SANITIZE)
  add_test(NAME "install: find_package and pkg-config consumers build, link and run"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/install_test.sh ${PROJECT_BINARY_DIR}
            ${GRAINWAVE_INSTALL_PKGCONFIGDIR} "${CMAKE_CXX_COMPILER_LAUNCHER}")
  set_tests_properties("install: find_package and pkg-config consumers build, link and run" PROPERTIES LABELS install)
endif()
