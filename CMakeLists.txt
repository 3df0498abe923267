# Builds ringlmp's LAMMPS plugin (plugins/*.cpp) against the headers of the installed lammps wheel.
# Run through scikit-build-core (pip install .), which installs the result into the ringlmp package.
cmake_minimum_required(VERSION 3.20)
project(ringlmp LANGUAGES CXX)

if(NOT SKBUILD)
  message(FATAL_ERROR "Build ringlmp with pip (pip install .), not with cmake directly")
endif()

find_package(Python COMPONENTS Interpreter REQUIRED)

# The wheel's CMake package config points at a wrong lmp path, so locate its headers and library ourselves.
execute_process(
  COMMAND "${Python_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/plugins/locate_lammps.py"
  OUTPUT_VARIABLE LAMMPS_LOCATIONS OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE LOCATE_RESULT)
if(NOT LOCATE_RESULT EQUAL 0)
  message(FATAL_ERROR "Cannot locate the lammps wheel's headers: is lammps[mpi] installed in the build environment?")
endif()
list(GET LAMMPS_LOCATIONS 0 LAMMPS_INCLUDE_DIR)
list(GET LAMMPS_LOCATIONS 1 MPI_INCLUDE_DIR)
message(STATUS "LAMMPS headers: ${LAMMPS_INCLUDE_DIR}; MPI headers: ${MPI_INCLUDE_DIR}")

file(GLOB PLUGIN_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/plugins/*.cpp")
add_library(ringlmpplugin MODULE ${PLUGIN_SOURCES})
set_target_properties(ringlmpplugin PROPERTIES PREFIX "" SUFFIX ".so" CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_include_directories(ringlmpplugin PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/plugins" "${LAMMPS_INCLUDE_DIR}"
                           "${MPI_INCLUDE_DIR}")
target_compile_definitions(ringlmpplugin PRIVATE LAMMPS_SMALLBIG)
# -fno-math-errno: sqrt is one instruction (the plugin never reads errno)
target_compile_options(ringlmpplugin PRIVATE -O3 -Wall -fno-math-errno)
# Symbols of liblammps and libmpi resolve at load time, from the process that loads the plugin.
target_link_options(ringlmpplugin PRIVATE -Wl,--allow-shlib-undefined)

install(TARGETS ringlmpplugin LIBRARY DESTINATION ringlmp)
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/templates/" DESTINATION ringlmp/templates)
