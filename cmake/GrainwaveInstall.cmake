# `cmake --install build --prefix PREFIX`: the static library, its public
# headers (version.hpp included), the CLI, the CMake package
# (find_package(grainwave) -> grainwave::grainwave), grainwave.pc, the docs,
# the man page (when help2man made it) and the bash completion.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(GRAINWAVE_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/grainwave" CACHE STRING
  "where grainwaveConfig.cmake goes, relative to the prefix")
set(GRAINWAVE_INSTALL_PKGCONFIGDIR "${CMAKE_INSTALL_LIBDIR}/pkgconfig" CACHE STRING
  "where grainwave.pc goes, relative to the prefix")

install(TARGETS grainwave_core EXPORT grainwaveTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS grainwave RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(GRAINWAVE_MPI)
  # the distributed route's module, found by the CLI relative to itself
  install(TARGETS grainwave_mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/grainwave)
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/grainwave DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/generated/grainwave/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/grainwave)

# The CMake package: targets, config (re-finds the dependencies), version.
install(EXPORT grainwaveTargets NAMESPACE grainwave:: DESTINATION ${GRAINWAVE_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/grainwaveConfig.cmake.in
  ${PROJECT_BINARY_DIR}/grainwaveConfig.cmake INSTALL_DESTINATION ${GRAINWAVE_INSTALL_CMAKEDIR})
# 0.x: a new minor version may change the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/grainwaveConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/grainwaveConfig.cmake ${PROJECT_BINARY_DIR}/grainwaveConfigVersion.cmake
  ${CMAKE_CURRENT_LIST_DIR}/FindCHOLMOD.cmake DESTINATION ${GRAINWAVE_INSTALL_CMAKEDIR})

# pkg-config: prefix relative to the .pc file, so the tree can be moved.
file(RELATIVE_PATH GRAINWAVE_PC_PREFIX_FROM_PCDIR "/prefix/${GRAINWAVE_INSTALL_PKGCONFIGDIR}" "/prefix")
string(REGEX REPLACE "/$" "" GRAINWAVE_PC_PREFIX_FROM_PCDIR "${GRAINWAVE_PC_PREFIX_FROM_PCDIR}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/grainwave.pc.in ${PROJECT_BINARY_DIR}/grainwave.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/grainwave.pc DESTINATION ${GRAINWAVE_INSTALL_PKGCONFIGDIR})

# Documentation.
file(GLOB GRAINWAVE_DOCS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${GRAINWAVE_DOCS} DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The man page, made from `grainwave --help` by help2man (Debian package
# help2man) when it is there; part of the default build, not of the
# `grainwave` target alone.
find_program(HELP2MAN_EXECUTABLE help2man)
mark_as_advanced(HELP2MAN_EXECUTABLE)
if(HELP2MAN_EXECUTABLE)
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/grainwave.1
    COMMAND ${HELP2MAN_EXECUTABLE} --no-info --section=1 "--name=${PROJECT_DESCRIPTION}"
            --include=${PROJECT_SOURCE_DIR}/docs/grainwave.h2m --output=${PROJECT_BINARY_DIR}/grainwave.1
            $<TARGET_FILE:grainwave>
    DEPENDS grainwave ${PROJECT_SOURCE_DIR}/docs/grainwave.h2m
    COMMENT "help2man: grainwave.1" VERBATIM)
  add_custom_target(grainwave_man ALL DEPENDS ${PROJECT_BINARY_DIR}/grainwave.1)
  install(FILES ${PROJECT_BINARY_DIR}/grainwave.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 OPTIONAL)
else()
  message(STATUS "help2man not found: no man page (install the Debian package help2man)")
endif()

install(FILES ${PROJECT_SOURCE_DIR}/share/bash-completion/completions/grainwave
  DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
