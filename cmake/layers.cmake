# robian_library(NAME SOURCES... [PUBLIC targets...] [PRIVATE targets...])
#
# One piece of a layer (docs/architecture.md): a static library whose own headers, and only those,
# are what a target linking it can include. The headers listed among SOURCES are linked into
# build/include/NAME/ under their repository paths ("engine/ctrnn.h"), and that directory is the
# library's include path: a piece that includes a header of a piece it does not link fails to
# compile, and tests/architecture/layers_test.py checks the direction of every include.
function(robian_library name)
  cmake_parse_arguments(L "" "" "PUBLIC;PRIVATE" ${ARGN})
  set(sources ${L_UNPARSED_ARGUMENTS})
  add_library(${name} STATIC ${sources})
  set(root ${PROJECT_BINARY_DIR}/include/${name})
  file(REMOVE_RECURSE ${root})  # a header removed from the list is no longer visible
  foreach(source IN LISTS sources)
    if(source MATCHES "\\.h$")
      file(RELATIVE_PATH path ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${source})
      get_filename_component(directory ${root}/${path} DIRECTORY)
      file(MAKE_DIRECTORY ${directory})
      file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${source} ${root}/${path} SYMBOLIC)
    endif()
  endforeach()
  target_include_directories(${name} PUBLIC ${root})
  target_link_libraries(${name} PUBLIC ${L_PUBLIC} PRIVATE ${L_PRIVATE} robian_warnings)
endfunction()
