# cmake -DMACROS=<the compiler's -dM -E output> -DOUTPUT=<reserved_macros.inc> -P reserved_macros.cmake
# Writes the macro names (those not starting with '_', which model files cannot use anyway) as
# C++ string literals, sorted, one per line: generator/names.cpp includes them.
file(STRINGS "${MACROS}" lines REGEX "^#define [A-Za-z][A-Za-z0-9_]*")
set(names "")
foreach(line IN LISTS lines)
  string(REGEX REPLACE "^#define ([A-Za-z][A-Za-z0-9_]*).*" "\\1" name "${line}")
  list(APPEND names "${name}")
endforeach()
list(REMOVE_DUPLICATES names)
list(SORT names)
set(text "// The macros of the compiler and libraries (cmake/reserved_macros.cmake); generated, do not edit.\n")
foreach(name IN LISTS names)
  string(APPEND text "\"${name}\",\n")
endforeach()
file(WRITE "${OUTPUT}.tmp" "${text}")
execute_process(COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${OUTPUT}.tmp" "${OUTPUT}")
file(REMOVE "${OUTPUT}.tmp")
