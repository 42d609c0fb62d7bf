# The include direction between hv's floors (docs/architecture.md, "Floors"): a file may
# include its own floor's headers and those of the floors listed for it, never a floor
# above. Run by ctest as Structure.Floors: cmake -DSOURCE_DIR=... -P check_floors.cmake
# Each line: a floor (a folder), then the floors it may include.
set(_floors
  "store/base"
  "store/model   store/base"
  "store/image   store/base"
  "store/spatial store/base store/model"
  "store         store/base store/model"
  "jobs/system   store/base"
  "ingest        store/base store/model store/image store/spatial store"
  "ops           store/base store/model store/spatial store"
  "render        store/base store/model store/image store/spatial store ops"
  "jobs          store/base store/model store/image store/spatial store jobs/system ingest ops render"
  "jobs/operators store/base store/model store/image store/spatial store jobs/system ingest ops render jobs"
  "jobs/serve    store/base store/model store/image store/spatial store jobs/system ingest ops render jobs jobs/operators"
  "jobs/cli      store/base store/model store/image store/spatial store jobs/system ingest ops render jobs jobs/operators jobs/serve")
# The floor a path lies in: the longest floor folder that starts it.
set(_names "")
foreach(line IN LISTS _floors)
  string(REGEX REPLACE " +" ";" parts "${line}")
  list(POP_FRONT parts name)
  list(APPEND _names ${name})
  set(_allowed_${name} ${name} ${parts})
endforeach()
function(floor_of path out)
  set(best "")
  foreach(name IN LISTS _names)
    string(LENGTH "${name}" n)
    string(LENGTH "${best}" nbest)
    if("${path}" MATCHES "^${name}/" AND n GREATER nbest)
      set(best ${name})
    endif()
  endforeach()
  set(${out} "${best}" PARENT_SCOPE)
endfunction()

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_floors.cmake: pass -DSOURCE_DIR=<the repository>")
endif()
file(GLOB_RECURSE _files RELATIVE ${SOURCE_DIR}
  ${SOURCE_DIR}/store/*.h ${SOURCE_DIR}/store/*.cpp ${SOURCE_DIR}/ingest/*.h ${SOURCE_DIR}/ingest/*.cpp
  ${SOURCE_DIR}/ops/*.h ${SOURCE_DIR}/ops/*.cpp ${SOURCE_DIR}/render/*.h ${SOURCE_DIR}/render/*.cpp
  ${SOURCE_DIR}/jobs/*.h ${SOURCE_DIR}/jobs/*.cpp ${SOURCE_DIR}/jobs/*.cpp.in)
set(_bad 0)
set(_checked 0)
foreach(f IN LISTS _files)
  floor_of(${f} from)
  if(from STREQUAL "")
    message(SEND_ERROR "${f}: in no floor of tests/structure/check_floors.cmake; add its folder there")
    math(EXPR _bad "${_bad} + 1")
    continue()
  endif()
  file(STRINGS ${SOURCE_DIR}/${f} lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\".*" "\\1" inc "${line}")
    math(EXPR _checked "${_checked} + 1")
    floor_of(${inc} to)
    if(to STREQUAL "")
      continue()  # not one of hv's folders (a generated file, a system header in quotes)
    endif()
    list(FIND _allowed_${from} ${to} at)
    if(at EQUAL -1)
      message(SEND_ERROR "${f}: includes ${inc}: floor ${from} may not include floor ${to} (docs/architecture.md, \"Floors\")")
      math(EXPR _bad "${_bad} + 1")
    endif()
  endforeach()
endforeach()
list(LENGTH _files nfiles)
if(_bad GREATER 0)
  message(FATAL_ERROR "${_bad} includes against the floors' direction")
endif()
message(STATUS "floors: ${nfiles} files, ${_checked} includes, all in the floors' direction")
