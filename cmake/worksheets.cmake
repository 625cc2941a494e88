# Writes the worksheets of MODELS (Markdown and HTML) (names in models/) into OUTPUT_DIR, clearing the directory's
# old worksheet files first. Run from the source directory so that banners name models/<m>.toml.
#   cmake -DELGEN=... -DELSIM=... -DSOURCE_DIR=... -DOUTPUT_DIR=... -DMODELS="a;b" -P worksheets.cmake
file(MAKE_DIRECTORY ${OUTPUT_DIR})
file(GLOB old ${OUTPUT_DIR}/*.md ${OUTPUT_DIR}/*.html ${OUTPUT_DIR}/*.svg ${OUTPUT_DIR}/*.csv)
if(old)
  file(REMOVE ${old})
endif()
# Both forms: <name>.md (committed) and <name>.html with KaTeX copied beside it (not committed).
foreach(name IN LISTS MODELS)
  foreach(format markdown html)
    execute_process(COMMAND ${ELGEN} worksheet models/${name}.toml --output-dir ${OUTPUT_DIR} --simulator ${ELSIM}
                            --format ${format}
                    WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "elgen worksheet models/${name}.toml --format ${format} failed:\n${err}")
    endif()
  endforeach()
endforeach()
message(STATUS "worksheets written to ${OUTPUT_DIR}: ${MODELS}")
