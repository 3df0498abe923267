# Builds ringlmp's LAMMPS plugin (plugins/*.cpp) in one of two ways:
# - through pip (scikit-build-core: pip install .), against the headers of the pinned lammps wheel, installed into
#   the ringlmp package;
# - with plain CMake against a site's LAMMPS (docs/guide/install.md, "Sites: your own LAMMPS"):
#     cmake -S . -B build -DLAMMPS_DIR=<prefix>/lib/cmake/LAMMPS     (an installed LAMMPS's CMake package), or
#     cmake -S . -B build -DLAMMPS_SOURCE_DIR=<lammps>/src           (a LAMMPS source tree, with the site's MPI)
#     cmake --build build && cmake --install build --prefix <dir>    (-> <dir>/lib/ringlmp/ringlmpplugin.so)
cmake_minimum_required(VERSION 3.20)
project(ringlmp LANGUAGES CXX)

# The LAMMPS versions the plugin is tested against (YYYYMMDD): the oldest by .ci/run's plain-CMake build
# (.ci/site_lammps.sh), the newest by the pip build's wheel; 29 Aug 2024 by hand. Older ones lack what the plugin
# uses: 23 Jun 2022 has another Pair::transfer_history, 6 Jan 2022 (Debian bookworm) no Neighbor::add_request.
set(RINGLMP_LAMMPS_OLDEST 20230802)
set(RINGLMP_LAMMPS_NEWEST 20250722)
set(RINGLMP_LAMMPS_TESTED "the stable releases 2 Aug 2023, 29 Aug 2024 and 22 Jul 2025")

# "29 Aug 2024" (version.h's LAMMPS_VERSION) -> 20240829 in out_var
function(lammps_date_number date_text out_var)
  set(months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
  if(NOT date_text MATCHES "^([0-9]+) ([A-Z][a-z][a-z]) ([0-9][0-9][0-9][0-9])$")
    message(FATAL_ERROR "Cannot read the LAMMPS version '${date_text}' (expected e.g. '29 Aug 2024')")
  endif()
  set(day ${CMAKE_MATCH_1})
  set(year ${CMAKE_MATCH_3})
  list(FIND months ${CMAKE_MATCH_2} month_index)
  math(EXPR number "${year} * 10000 + (${month_index} + 1) * 100 + ${day}")
  set(${out_var} ${number} PARENT_SCOPE)
endfunction()

# 20240829 -> "29 Aug 2024", the version string LAMMPS compares with a plugin's
function(lammps_date_text number out_var)
  set(months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
  math(EXPR year "${number} / 10000")
  math(EXPR month_index "${number} / 100 % 100 - 1")
  math(EXPR day "${number} % 100")
  list(GET months ${month_index} month)
  set(${out_var} "${day} ${month} ${year}" PARENT_SCOPE)
endfunction()

if(SKBUILD)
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
  set(RINGLMP_INCLUDE_DIRS "${LAMMPS_INCLUDE_DIR}" "${MPI_INCLUDE_DIR}")
  set(RINGLMP_DEFINITIONS LAMMPS_SMALLBIG)
  set(RINGLMP_INSTALL_DIR ringlmp)
else()
  include("${CMAKE_CURRENT_SOURCE_DIR}/plugins/site_lammps.cmake")
endif()

file(GLOB PLUGIN_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/plugins/*.cpp")
add_library(ringlmpplugin MODULE ${PLUGIN_SOURCES})
set_target_properties(ringlmpplugin PROPERTIES PREFIX "" SUFFIX ".so" CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_include_directories(ringlmpplugin PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/plugins" ${RINGLMP_INCLUDE_DIRS})
target_compile_definitions(ringlmpplugin PRIVATE ${RINGLMP_DEFINITIONS})
# -fno-math-errno: sqrt is one instruction (the plugin never reads errno); -fno-trapping-math: arithmetic may be
# done before the branch that uses it (the plugin traps no floating-point exception), which lets the pkdgrav law's
# batch loops (plugins/pkdgrav_batch.h) be vectorised. Neither changes a value.
target_compile_options(ringlmpplugin PRIVATE -O3 -Wall -fno-math-errno -fno-trapping-math ${RINGLMP_COMPILE_OPTIONS})
# Symbols of liblammps and libmpi resolve at load time, from the process that loads the plugin (so the plugin
# uses the MPI library of the lmp that loads it, never a second one).
target_link_options(ringlmpplugin PRIVATE -Wl,--allow-shlib-undefined)

install(TARGETS ringlmpplugin LIBRARY DESTINATION ${RINGLMP_INSTALL_DIR})
if(SKBUILD)
  install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/templates/" DESTINATION ringlmp/templates)
endif()
