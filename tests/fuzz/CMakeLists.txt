# scripts/fuzz configures a clang build with -DELGEN_BUILD_FUZZ=ON and the fuzzer's
# instrumentation in CMAKE_CXX_FLAGS; this adds the libFuzzer target.
add_executable(model_reader_fuzz model_reader_fuzz.cpp)
target_link_libraries(model_reader_fuzz PRIVATE elgen::core)
target_link_options(model_reader_fuzz PRIVATE -fsanitize=fuzzer)
# The writers: escaping functions, the page converter, a model's reports and worksheet.
add_executable(writers_fuzz writers_fuzz.cpp)
target_link_libraries(writers_fuzz PRIVATE elgen::core)
target_link_options(writers_fuzz PRIVATE -fsanitize=fuzzer)
