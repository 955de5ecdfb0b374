# FindQwt: Qwt (>= 6.2) built for Qt 6.
#
# Looks first in QWT_ROOT (a qmake-style install prefix, as scripts/setup.sh makes on
# Debian 12), then in the distribution's places (libqwt-qt6-dev on Debian 14 and recent
# Ubuntu). Defines the imported target Qwt::Qwt and Qwt_VERSION.
include(FindPackageHandleStandardArgs)

set(_qwt_hints)
if(QWT_ROOT)
  list(APPEND _qwt_hints "${QWT_ROOT}")
endif()
if(DEFINED ENV{QWT_ROOT})
  list(APPEND _qwt_hints "$ENV{QWT_ROOT}")
endif()

find_path(Qwt_INCLUDE_DIR qwt_plot.h
  HINTS ${_qwt_hints}
  PATH_SUFFIXES include qwt-qt6 qt6/qwt include/qwt-qt6 include/qt6/qwt
  NO_CMAKE_SYSTEM_PATH)
find_path(Qwt_INCLUDE_DIR qwt_plot.h
  PATH_SUFFIXES qwt-qt6 qt6/qwt)

find_library(Qwt_LIBRARY NAMES qwt qwt-qt6
  HINTS ${_qwt_hints}
  PATH_SUFFIXES lib lib64
  NO_CMAKE_SYSTEM_PATH)
find_library(Qwt_LIBRARY NAMES qwt-qt6)

if(Qwt_INCLUDE_DIR AND EXISTS "${Qwt_INCLUDE_DIR}/qwt_global.h")
  file(STRINGS "${Qwt_INCLUDE_DIR}/qwt_global.h" _qwt_version_line
       REGEX "^#define[ \t]+QWT_VERSION_STR[ \t]+\"[0-9.]+\"")
  string(REGEX REPLACE ".*\"([0-9.]+)\".*" "\\1" Qwt_VERSION "${_qwt_version_line}")
endif()

find_package_handle_standard_args(Qwt
  REQUIRED_VARS Qwt_LIBRARY Qwt_INCLUDE_DIR
  VERSION_VAR Qwt_VERSION)

if(Qwt_FOUND AND NOT TARGET Qwt::Qwt)
  add_library(Qwt::Qwt UNKNOWN IMPORTED)
  set_target_properties(Qwt::Qwt PROPERTIES
    IMPORTED_LOCATION "${Qwt_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${Qwt_INCLUDE_DIR}"
    INTERFACE_COMPILE_DEFINITIONS "QWT_DLL")
  target_link_libraries(Qwt::Qwt INTERFACE Qt6::Widgets)
  # A prefix install is not on the loader's path: record it in the binaries' RUNPATH.
  get_filename_component(_qwt_libdir "${Qwt_LIBRARY}" DIRECTORY)
  set(Qwt_LIBRARY_DIR "${_qwt_libdir}" CACHE INTERNAL "")
endif()
mark_as_advanced(Qwt_INCLUDE_DIR Qwt_LIBRARY)
