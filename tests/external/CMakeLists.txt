# A user's project: generate a model of its own with the installed elgen and link it.
cmake_minimum_required(VERSION 3.20)
project(elgen_external_user LANGUAGES CXX)
find_package(elgen REQUIRED)
elgen_add_model(user_pendulum MODEL ${CMAKE_CURRENT_SOURCE_DIR}/user_pendulum.toml)
add_executable(pendulum_user main.cpp)
target_link_libraries(pendulum_user PRIVATE user_pendulum)
# A simulator with elsim's command line for the user's model (what elgen worksheet runs).
elgen_add_simulator(user_simulator MODELS user_pendulum)
# elgen_add_model and elgen_add_worksheet on the same model file.
elgen_add_worksheet(user_sheet MODEL ${CMAKE_CURRENT_SOURCE_DIR}/user_pendulum.toml)
# The README's embedding example, compiled as written.
if(README_EXAMPLE_DIR)
  elgen_add_model(my_model MODEL ${README_EXAMPLE_DIR}/my_model.toml)
  add_executable(my_program ${README_EXAMPLE_DIR}/my_program.cpp)
  target_link_libraries(my_program PRIVATE my_model)
endif()
