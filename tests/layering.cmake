# The generator's layers, lowest first: a source file may include its own header and headers of
# lower layers only (no back edges, no cycles). Run as cmake -DGENERATOR=<dir> -P layering.cmake.
set(layers
  "model_error expression escape names files" # 0: messages, expressions, escaping, names, files
  "toml_document canonical"                 # 1: a model file's TOML; canonical order of expressions
  "polynomial"                              # 2: polynomial ring, trigonometric reduction
  "model trig_forms cse printer derivative" # 3: model files; angle forms; CSE; printing; derivatives
  "model_reader"                            # 4: the reading context (and parse_model)
  "model_mechanics model_events model_constraints model_expectations model_experiments"  # 5: a reader per part
  "euler_lagrange antiderivative display"   # 6: derivation; closed-form jumps; display forms
  "equation_match events constraints linearization"  # 7: matching equations; events; constraint forces; small oscillations
  "report codegen"                          # 8: derive output; generated C++
  "check"                                   # 9: hand against derived
  "figures html"                            # 10: figure data and scripts; the HTML page
  "mechanism"                               # 11: mechanism pictures and animation frames
  "worksheet"                               # 12: worksheets
  "elgen_main")                             # 13: the command line
set(level 0)
foreach(layer IN LISTS layers)
  separate_arguments(names UNIX_COMMAND "${layer}")
  foreach(name IN LISTS names)
    set(layer_of_${name} ${level})
  endforeach()
  math(EXPR level "${level} + 1")
endforeach()
file(GLOB sources "${GENERATOR}/*.cpp" "${GENERATOR}/*.hpp")
set(problems "")
foreach(source IN LISTS sources)
  get_filename_component(name "${source}" NAME_WE)
  if(NOT DEFINED layer_of_${name})
    string(APPEND problems "\n  ${name}: not in any layer (add it to tests/layering.cmake)")
    continue()
  endif()
  file(STRINGS "${source}" includes REGEX "^#include \"[a-z_]+\\.hpp\"")
  foreach(line IN LISTS includes)
    string(REGEX REPLACE "^#include \"([a-z_]+)\\.hpp\".*" "\\1" included "${line}")
    if(included STREQUAL name)
      continue()
    endif()
    if(NOT DEFINED layer_of_${included})
      string(APPEND problems "\n  ${name} includes ${included}.hpp, which is in no layer")
    elseif(NOT layer_of_${included} LESS layer_of_${name})
      string(APPEND problems "\n  ${name} (layer ${layer_of_${name}}) includes ${included}.hpp (layer ${layer_of_${included}})")
    endif()
  endforeach()
endforeach()
if(problems)
  message(FATAL_ERROR "generator layering broken:${problems}")
endif()
