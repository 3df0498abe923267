# The plain-CMake build against a site's LAMMPS (included by CMakeLists.txt outside pip). Sets
# RINGLMP_INCLUDE_DIRS, RINGLMP_DEFINITIONS and RINGLMP_INSTALL_DIR from one of
#   -DLAMMPS_DIR=<prefix>/lib/cmake/LAMMPS   an installed LAMMPS's CMake package (find_package(LAMMPS CONFIG)), or
#   -DLAMMPS_SOURCE_DIR=<lammps>/src        the source tree a site's lmp was built from, with the site's MPI
#                                           (-DBUILD_MPI=OFF: a serial LAMMPS, STUBS/mpi.h; -DLAMMPS_SIZES as LAMMPS's)
# The plugin is compiled only (no link to liblammps or libmpi): both resolve from the lmp process that loads it.

set(RINGLMP_HOW "Build the plugin against a site's LAMMPS with one of\n"
    "  cmake -S . -B build -DLAMMPS_DIR=<prefix>/lib/cmake/LAMMPS   (the CMake package of an installed LAMMPS)\n"
    "  cmake -S . -B build -DLAMMPS_SOURCE_DIR=<lammps>/src        (the source tree your lmp was built from)\n"
    "or install ringlmp with pip (pip install .), which builds it against the pinned lammps wheel.")

if(LAMMPS_DIR AND LAMMPS_SOURCE_DIR)
  message(FATAL_ERROR "Give LAMMPS_DIR or LAMMPS_SOURCE_DIR, not both (LAMMPS_DIR=${LAMMPS_DIR}, "
          "LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR})")
endif()

# the first of `dirs` (or its lammps/ subfolder) that holds lammps.h, in out_var
function(lammps_header_dir dirs out_var)
  foreach(dir IN LISTS dirs)
    foreach(candidate "${dir}" "${dir}/lammps")
      if(EXISTS "${candidate}/lammps.h")
        set(${out_var} "${candidate}" PARENT_SCOPE)
        return()
      endif()
    endforeach()
  endforeach()
  message(FATAL_ERROR "No lammps.h in the LAMMPS include directories '${dirs}'")
endfunction()

# include directories, compile definitions and options of an imported target (MPI::MPI_CXX): compile with them,
# link nothing
function(compile_usage target)
  foreach(property INCLUDE_DIRECTORIES COMPILE_DEFINITIONS COMPILE_OPTIONS)
    get_target_property(values ${target} INTERFACE_${property})
    if(values)
      set(RINGLMP_MPI_${property} ${values} PARENT_SCOPE)
    endif()
  endforeach()
endfunction()

if(LAMMPS_DIR)
  if(NOT EXISTS "${LAMMPS_DIR}/LAMMPSConfig.cmake")
    message(FATAL_ERROR "No LAMMPSConfig.cmake in LAMMPS_DIR=${LAMMPS_DIR}: give the folder of an installed "
            "LAMMPS's CMake package, <prefix>/lib/cmake/LAMMPS (or lib64/cmake/LAMMPS)")
  endif()
  if(EXISTS "${LAMMPS_DIR}/../../__init__.py" AND EXISTS "${LAMMPS_DIR}/../../liblammps.so.0")
    message(FATAL_ERROR "LAMMPS_DIR=${LAMMPS_DIR} is the CMake package of a PyPI lammps wheel, whose paths are "
            "wrong (it looks for lmp and the headers one folder above the wheel). pip install . builds against the "
            "pinned wheel; for another wheel, lay it out as an installed prefix first, as .ci/site_lammps.sh does.")
  endif()
  find_package(LAMMPS CONFIG REQUIRED)
  # LAMMPS's package version: 2024.8.29.1 (year.month.day.update, since 2023) or 20210929 (before)
  if(LAMMPS_VERSION MATCHES "^([0-9][0-9][0-9][0-9])\\.([0-9]+)\\.([0-9]+)")
    math(EXPR LAMMPS_VERSION_NUMBER "${CMAKE_MATCH_1} * 10000 + ${CMAKE_MATCH_2} * 100 + ${CMAKE_MATCH_3}")
  elseif(LAMMPS_VERSION MATCHES "^([0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9])")
    set(LAMMPS_VERSION_NUMBER ${CMAKE_MATCH_1})
  else()
    message(FATAL_ERROR "Cannot read the version '${LAMMPS_VERSION}' of the LAMMPS package in ${LAMMPS_DIR}")
  endif()
  set(RINGLMP_LAMMPS_FOUND "the LAMMPS package in ${LAMMPS_DIR}")

  get_target_property(lammps_includes LAMMPS::lammps INTERFACE_INCLUDE_DIRECTORIES)
  lammps_header_dir("${lammps_includes}" LAMMPS_HEADER_DIR)
  get_target_property(LAMMPS_DEFINITIONS LAMMPS::lammps INTERFACE_COMPILE_DEFINITIONS)
  if(NOT LAMMPS_DEFINITIONS)
    set(LAMMPS_DEFINITIONS LAMMPS_SMALLBIG)
  endif()
  # std::string's ABI must be liblammps's (the plugin calls functions taking strings): libraries built for
  # manylinux2014, as PyPI's LAMMPS 29 Aug 2024, have the old one. utils::strmatch (the plugin calls it) shows which.
  get_target_property(lammps_configurations LAMMPS::lammps IMPORTED_CONFIGURATIONS)
  list(GET lammps_configurations 0 lammps_configuration)
  get_target_property(LAMMPS_LIBRARY_FILE LAMMPS::lammps IMPORTED_LOCATION_${lammps_configuration})
  execute_process(COMMAND "${CMAKE_NM}" -D --defined-only "${LAMMPS_LIBRARY_FILE}" OUTPUT_VARIABLE lammps_symbols
                  ERROR_QUIET)
  string(FIND "${lammps_symbols}" "_ZN9LAMMPS_NS5utils8strmatchERKSs" old_string_abi)
  string(FIND "${lammps_symbols}" "_ZN9LAMMPS_NS5utils8strmatchERKNSt7__cxx11" new_string_abi)
  if(old_string_abi GREATER_EQUAL 0)
    list(APPEND LAMMPS_DEFINITIONS _GLIBCXX_USE_CXX11_ABI=0)
    set(RINGLMP_STRING_ABI "pre-C++11 (_GLIBCXX_USE_CXX11_ABI=0)")
  elseif(new_string_abi GREATER_EQUAL 0)
    set(RINGLMP_STRING_ABI "C++11")
  else()
    set(RINGLMP_STRING_ABI "the compiler's default")
    message(WARNING "Cannot read the std::string ABI of ${LAMMPS_LIBRARY_FILE} (no utils::strmatch among its "
            "symbols): the plugin gets the compiler's default, which must be the one LAMMPS was built with")
  endif()
  # LAMMPSConfig.cmake has found the MPI its LAMMPS was built with (find_dependency(MPI)); a serial LAMMPS links
  # none and needs its STUBS mpi.h
  get_target_property(lammps_links LAMMPS::lammps INTERFACE_LINK_LIBRARIES)
  if(lammps_links AND "MPI::MPI_CXX" IN_LIST lammps_links)
    compile_usage(MPI::MPI_CXX)
    set(RINGLMP_MPI "MPI ${MPI_CXX_VERSION}, headers ${MPI_CXX_INCLUDE_DIRS}")
  else()
    find_path(RINGLMP_STUBS_DIR mpi.h PATHS "${LAMMPS_HEADER_DIR}" "${LAMMPS_HEADER_DIR}/STUBS" NO_DEFAULT_PATH)
    if(NOT RINGLMP_STUBS_DIR)
      message(FATAL_ERROR "The LAMMPS package in ${LAMMPS_DIR} was built without MPI and ships no STUBS mpi.h: "
              "build with -DLAMMPS_SOURCE_DIR=<its source>/src -DBUILD_MPI=OFF")
    endif()
    set(RINGLMP_MPI_INCLUDE_DIRECTORIES "${RINGLMP_STUBS_DIR}")
    set(RINGLMP_MPI "none (a serial LAMMPS: ${RINGLMP_STUBS_DIR}/mpi.h)")
  endif()

elseif(LAMMPS_SOURCE_DIR)
  get_filename_component(LAMMPS_SOURCE_DIR "${LAMMPS_SOURCE_DIR}" ABSOLUTE)
  if(NOT EXISTS "${LAMMPS_SOURCE_DIR}/lammps.h" OR NOT EXISTS "${LAMMPS_SOURCE_DIR}/version.h")
    message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR} is not a LAMMPS src folder (no lammps.h and "
            "version.h): give <lammps>/src of the source tree your lmp was built from")
  endif()
  file(STRINGS "${LAMMPS_SOURCE_DIR}/version.h" version_line REGEX "^#define LAMMPS_VERSION ")
  if(NOT version_line MATCHES "\"([^\"]+)\"")
    message(FATAL_ERROR "No LAMMPS_VERSION in ${LAMMPS_SOURCE_DIR}/version.h")
  endif()
  lammps_date_number("${CMAKE_MATCH_1}" LAMMPS_VERSION_NUMBER)
  set(LAMMPS_VERSION "${CMAKE_MATCH_1}")
  set(RINGLMP_LAMMPS_FOUND "the LAMMPS source tree ${LAMMPS_SOURCE_DIR}")
  set(LAMMPS_HEADER_DIR "${LAMMPS_SOURCE_DIR}")

  # as LAMMPS's own CMake options: the integer sizes and MPI must be those the site's lmp was built with
  set(LAMMPS_SIZES "smallbig" CACHE STRING "LAMMPS integer sizes of the site's build: smallbig, bigbig or smallsmall")
  set_property(CACHE LAMMPS_SIZES PROPERTY STRINGS smallbig bigbig smallsmall)
  string(TOUPPER "${LAMMPS_SIZES}" sizes)
  if(NOT sizes MATCHES "^(SMALLBIG|BIGBIG|SMALLSMALL)$")
    message(FATAL_ERROR "LAMMPS_SIZES=${LAMMPS_SIZES}: must be smallbig, bigbig or smallsmall")
  endif()
  set(LAMMPS_DEFINITIONS LAMMPS_${sizes})
  option(BUILD_MPI "The site's LAMMPS was built with MPI (OFF: a serial LAMMPS, STUBS/mpi.h)" ON)
  if(BUILD_MPI)
    find_package(MPI REQUIRED COMPONENTS CXX)
    compile_usage(MPI::MPI_CXX)
    set(RINGLMP_MPI "MPI ${MPI_CXX_VERSION}, headers ${MPI_CXX_INCLUDE_DIRS}")
  else()
    set(RINGLMP_MPI_INCLUDE_DIRECTORIES "${LAMMPS_SOURCE_DIR}/STUBS")
    set(RINGLMP_MPI "none (a serial LAMMPS: ${LAMMPS_SOURCE_DIR}/STUBS/mpi.h)")
  endif()

else()
  message(FATAL_ERROR "No LAMMPS to build against: outside pip, CMakeLists.txt needs LAMMPS_DIR or "
          "LAMMPS_SOURCE_DIR.\n" ${RINGLMP_HOW})
endif()

lammps_date_text(${LAMMPS_VERSION_NUMBER} LAMMPS_VERSION_TEXT)
if(LAMMPS_VERSION_NUMBER LESS RINGLMP_LAMMPS_OLDEST)
  lammps_date_text(${RINGLMP_LAMMPS_OLDEST} oldest_text)
  message(FATAL_ERROR "LAMMPS ${LAMMPS_VERSION_TEXT} (${RINGLMP_LAMMPS_FOUND}) is older than ringlmp's plugin "
          "supports: LAMMPS ${oldest_text} or newer is needed (tested: ${RINGLMP_LAMMPS_TESTED}). Older versions "
          "lack APIs the plugin uses (Pair::transfer_history of today, Neighbor::add_request, Modify::get_fix_by_id).")
endif()
if(LAMMPS_VERSION_NUMBER GREATER RINGLMP_LAMMPS_NEWEST)
  message(WARNING "LAMMPS ${LAMMPS_VERSION_TEXT} is newer than ringlmp's plugin has been tested with "
          "(${RINGLMP_LAMMPS_TESTED}): check it with tests/plugins/test_site_lammps.py (docs/guide/install.md)")
endif()
message(STATUS "ringlmp plugin for LAMMPS ${LAMMPS_VERSION_TEXT} (${LAMMPS_VERSION}) from ${RINGLMP_LAMMPS_FOUND}")
message(STATUS "  headers: ${LAMMPS_HEADER_DIR}; definitions: ${LAMMPS_DEFINITIONS}; MPI: ${RINGLMP_MPI}")
if(RINGLMP_STRING_ABI)
  message(STATUS "  std::string ABI of ${LAMMPS_LIBRARY_FILE}: ${RINGLMP_STRING_ABI}")
endif()

set(RINGLMP_INCLUDE_DIRS "${LAMMPS_HEADER_DIR}" ${RINGLMP_MPI_INCLUDE_DIRECTORIES})
# the version string the plugin registers its styles with (LAMMPS warns when it differs from its own)
set(RINGLMP_DEFINITIONS ${LAMMPS_DEFINITIONS} ${RINGLMP_MPI_COMPILE_DEFINITIONS}
    "RINGLMP_LAMMPS_VERSION=\"${LAMMPS_VERSION_TEXT}\"")
set(RINGLMP_COMPILE_OPTIONS ${RINGLMP_MPI_COMPILE_OPTIONS})
set(RINGLMP_INSTALL_DIR lib/ringlmp)
