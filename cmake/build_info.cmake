# Script mode (cmake -P): writes OUTPUT from TEMPLATE with the project VERSION and the commit of
# SOURCE_DIR, only when it changes, so every build carries the commit it was built from without
# recompiling anything when the commit is the same.
#   cmake -DSOURCE_DIR=... -DTEMPLATE=... -DOUTPUT=... -DVERSION=... -P build_info.cmake
set(ROBIAN_VERSION "${VERSION}")
set(ROBIAN_COMMIT "unknown")
find_program(_git git)
if(_git AND EXISTS "${SOURCE_DIR}/.git")
  execute_process(COMMAND "${_git}" -C "${SOURCE_DIR}" describe --always --dirty --abbrev=12
                  OUTPUT_VARIABLE _described OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _status ERROR_QUIET)
  if(_status EQUAL 0 AND _described)
    set(ROBIAN_COMMIT "${_described}")
  endif()
endif()
configure_file("${TEMPLATE}" "${OUTPUT}.new" @ONLY)
file(COPY_FILE "${OUTPUT}.new" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.new")
