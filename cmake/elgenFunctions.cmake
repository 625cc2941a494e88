# elgen_add_model(<target> MODEL <file.toml> [OUTPUT_DIR <dir>])
#
# Generates <name>.hpp from the model file into OUTPUT_DIR (default
# ${CMAKE_CURRENT_BINARY_DIR}/generated) at build time, whenever the model file or elgen
# changes, and makes <target> a library that compiles the generated code under
# -Wall -Wextra -Werror and carries its include directory and elgen::runtime to its users.
# The generated header is included as "<name>.hpp"; the model is elgen::models::<name>.
function(elgen_add_model target)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "MODEL;OUTPUT_DIR" "")
  if(NOT ARG_MODEL)
    message(FATAL_ERROR "elgen_add_model(${target}): MODEL <file.toml> is required")
  endif()
  get_filename_component(model_file "${ARG_MODEL}" ABSOLUTE)
  get_filename_component(model_name "${model_file}" NAME_WE)
  if(NOT ARG_OUTPUT_DIR)
    set(ARG_OUTPUT_DIR "${CMAKE_CURRENT_BINARY_DIR}/generated")
  endif()
  set(header "${ARG_OUTPUT_DIR}/${model_name}.hpp")
  add_custom_command(
    OUTPUT "${header}"
    COMMAND elgen::elgen generate "${model_file}" --output-dir "${ARG_OUTPUT_DIR}"
    DEPENDS "${model_file}" elgen::elgen
    COMMENT "elgen: generating ${model_name}.hpp from ${model_name}.toml"
    VERBATIM)
  set(stub "${CMAKE_CURRENT_BINARY_DIR}/elgen_model_stubs/${model_name}.cpp")
  file(GENERATE OUTPUT "${stub}" CONTENT
"// Compiles the generated model once, under the warnings generated code must pass.
#include \"${model_name}.hpp\"
namespace elgen::models { const char* ${model_name}_model_file() { return ${model_name}::model_file; } }
")
  add_library(${target} STATIC "${stub}" "${header}")
  target_include_directories(${target} PUBLIC "$<BUILD_INTERFACE:${ARG_OUTPUT_DIR}>")
  target_link_libraries(${target} PUBLIC elgen::runtime)
  target_compile_features(${target} PUBLIC cxx_std_17)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  set_target_properties(${target} PROPERTIES ELGEN_MODEL_HEADER "${header}" ELGEN_MODEL_NAME "${model_name}")
endfunction()
