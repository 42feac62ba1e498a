# The parts of grainscope and the walls between them (docs/architecture.md).
#
# Every part is a library whose headers are reached only through its own prefix:
# `#include "runfile/recorder.h"` resolves through a directory that holds a single link,
# build/include/<part>/<part> -> the part's source directory, and only targets that link the
# part get that directory. A file that includes a part it does not link fails to compile
# ("No such file or directory"); gs_part_walls() also refuses, at configure time, a link to a
# part outside the allowed list. Inside a part, files include each other by bare name.

# gs_part_headers(TARGET PREFIX DIR): the headers of DIR reachable as "PREFIX/x.h" from TARGET
# and from everything that links it.
function(gs_part_headers target prefix dir)
  set(_inc ${CMAKE_BINARY_DIR}/include/${prefix})
  file(MAKE_DIRECTORY ${_inc})
  if(NOT EXISTS ${_inc}/${prefix})
    file(CREATE_LINK ${dir} ${_inc}/${prefix} SYMBOLIC)
  endif()
  target_include_directories(${target} PUBLIC ${_inc})
endfunction()

# gs_part_walls(TARGET ALLOWED...): TARGET may link no grainscope_* library but ALLOWED.
function(gs_part_walls target)
  get_target_property(_links ${target} LINK_LIBRARIES)
  foreach(_lib IN LISTS _links)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" _lib "${_lib}")
    if(_lib MATCHES "^grainscope_" AND NOT _lib IN_LIST ARGN)
      message(FATAL_ERROR "${target} must not depend on ${_lib} (allowed: ${ARGN}; docs/architecture.md)")
    endif()
  endforeach()
endfunction()
