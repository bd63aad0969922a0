# The Python module `grainwave` (docs/python.md): pybind11 bindings of the
# library (src/*.cpp, one file per area) plus the pure-Python layer in
# grainwave/.  The package is assembled in the build tree as
# ${CMAKE_CURRENT_BINARY_DIR}/grainwave (PYTHONPATH=build/python) and
# installed into the site-packages path under the install prefix.
#
# The interpreter: Debian's /usr/bin/python3 (the one whose python3-numpy,
# -scipy, -matplotlib and -h5py scripts/setup.sh installs), unless
# Python_EXECUTABLE is given; an interpreter earlier on PATH (pyenv, conda)
# has none of those packages.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "grainwave: Python module not built (needs python3-dev and python3-pybind11; scripts/setup.sh installs them)")
  if(GRAINWAVE_BUILD_TESTS)
    # One test that says so and is reported as skipped.
    add_test(NAME "python: module not built" COMMAND ${CMAKE_COMMAND} -E echo
      "skipped: the Python module is not built (install python3-dev and python3-pybind11, re-run cmake)")
    set_tests_properties("python: module not built" PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:" LABELS python)
  endif()
  return()
endif()
message(STATUS "grainwave: Python module for ${Python_EXECUTABLE} (pybind11 ${pybind11_VERSION})")

file(GLOB GRAINWAVE_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no link-time optimisation (the library is not LTO-compiled
# either, and the LTO link of the bindings costs minutes).
pybind11_add_module(_grainwave NO_EXTRAS ${GRAINWAVE_PYTHON_SOURCES})
target_include_directories(_grainwave PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(_grainwave PRIVATE grainwave_core grainwave_warnings)
set(GRAINWAVE_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/grainwave)
set_target_properties(_grainwave PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${GRAINWAVE_PYTHON_PACKAGE_DIR})

# The pure-Python files, copied beside the extension at every build.
file(GLOB GRAINWAVE_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grainwave/*.py)
set(GRAINWAVE_PYTHON_COPIES)
foreach(f ${GRAINWAVE_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${GRAINWAVE_PYTHON_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${GRAINWAVE_PYTHON_PACKAGE_DIR}/${name}
    DEPENDS ${f})
  list(APPEND GRAINWAVE_PYTHON_COPIES ${GRAINWAVE_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(grainwave_python_files ALL DEPENDS ${GRAINWAVE_PYTHON_COPIES})
add_dependencies(_grainwave grainwave_python_files)

# Installed as PREFIX/lib/pythonX.Y/site-packages/grainwave (the
# interpreter's own scheme, with the prefix put in).
execute_process(
  COMMAND ${Python_EXECUTABLE} -c
    "import sysconfig; print(sysconfig.get_path('platlib', 'posix_prefix', vars={'platbase': '', 'base': ''}).lstrip('/'))"
  OUTPUT_VARIABLE GRAINWAVE_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
set(GRAINWAVE_PYTHON_INSTALL_DIR ${GRAINWAVE_PYTHON_SITE} CACHE STRING
  "Where `cmake --install` puts the Python package, relative to CMAKE_INSTALL_PREFIX")
install(TARGETS _grainwave LIBRARY DESTINATION ${GRAINWAVE_PYTHON_INSTALL_DIR}/grainwave)
install(FILES ${GRAINWAVE_PYTHON_FILES} DESTINATION ${GRAINWAVE_PYTHON_INSTALL_DIR}/grainwave)

# Tests: python/tests/test_*.py and the examples at small sizes, run with
# the build tree's package first on PYTHONPATH.
if(GRAINWAVE_BUILD_TESTS)
  set(GRAINWAVE_PYTHON_ENV
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "GRAINWAVE_CLI=$<TARGET_FILE:grainwave>"
    "GRAINWAVE_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "MPLBACKEND=Agg" "OMP_THREAD_LIMIT=1")
  file(GLOB GRAINWAVE_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t ${GRAINWAVE_PYTHON_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME "python: ${name}" COMMAND ${Python_EXECUTABLE} ${t})
    set_tests_properties("python: ${name}" PROPERTIES ENVIRONMENT "${GRAINWAVE_PYTHON_ENV}"
      SKIP_RETURN_CODE 77 LABELS python)
  endforeach()
  file(GLOB GRAINWAVE_PYTHON_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/examples/[a-z]*.py)
  foreach(e ${GRAINWAVE_PYTHON_EXAMPLES})
    get_filename_component(name ${e} NAME_WE)
    add_test(NAME "python example: ${name}"
      COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_example.py ${e}
              ${CMAKE_CURRENT_BINARY_DIR}/example-out/${name})
    set_tests_properties("python example: ${name}" PROPERTIES ENVIRONMENT "${GRAINWAVE_PYTHON_ENV}"
      SKIP_RETURN_CODE 77 LABELS python)
  endforeach()
endif()
