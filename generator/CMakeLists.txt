add_library(elgen_core STATIC
  expression.cpp
  model.cpp
  euler_lagrange.cpp
  polynomial.cpp
  canonical.cpp
  cse.cpp
  derivative.cpp
  printer.cpp
  codegen.cpp
  report.cpp
  events.cpp
  check.cpp
  trig_forms.cpp
  equation_match.cpp
  antiderivative.cpp
  display.cpp
  figures.cpp
  html.cpp
  mechanism.cpp
  worksheet.cpp)
add_library(elgen::core ALIAS elgen_core)
target_include_directories(elgen_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(elgen_core PUBLIC PkgConfig::GINAC elgen::runtime PRIVATE Eigen3::Eigen toml11::toml11)
target_compile_features(elgen_core PUBLIC cxx_std_17)
target_compile_options(elgen_core PRIVATE ${ELGEN_WARNINGS})
target_compile_definitions(elgen_core PRIVATE ELGEN_VERSION="${PROJECT_VERSION}")

add_executable(elgen elgen_main.cpp)
add_executable(elgen::elgen ALIAS elgen)
target_link_libraries(elgen PRIVATE elgen_core CLI11::CLI11)
target_compile_options(elgen PRIVATE ${ELGEN_WARNINGS})
