add_library(elgen_runtime STATIC src/runtime.cpp src/complementarity.cpp src/erased_runs.cpp)
add_library(elgen::runtime ALIAS elgen_runtime)
target_include_directories(elgen_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(elgen_runtime PUBLIC Eigen3::Eigen)
target_compile_features(elgen_runtime PUBLIC cxx_std_17)
target_compile_options(elgen_runtime PRIVATE ${ELGEN_WARNINGS})
# Position independent: the Python module (a shared library) links it.
set_target_properties(elgen_runtime PROPERTIES EXPORT_NAME runtime POSITION_INDEPENDENT_CODE ON)
