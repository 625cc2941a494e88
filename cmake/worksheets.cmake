# Writes the worksheets of MODELS (names in models/) into OUTPUT_DIR, clearing the directory's
# old worksheet files first. Run from the source directory so that banners name models/<m>.toml.
#   cmake -DELGEN=... -DELSIM=... -DSOURCE_DIR=... -DOUTPUT_DIR=... -DMODELS="a;b" -P worksheets.cmake
file(MAKE_DIRECTORY ${OUTPUT_DIR})
file(GLOB old ${OUTPUT_DIR}/*.md ${OUTPUT_DIR}/*.svg ${OUTPUT_DIR}/*.csv)
if(old)
  file(REMOVE ${old})
endif()
foreach(name IN LISTS MODELS)
  execute_process(COMMAND ${ELGEN} worksheet models/${name}.toml --output-dir ${OUTPUT_DIR} --simulator ${ELSIM}
                  WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "elgen worksheet models/${name}.toml failed:\n${err}")
  endif()
endforeach()
message(STATUS "worksheets written to ${OUTPUT_DIR}: ${MODELS}")
