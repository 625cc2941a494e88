# A user's project: generate a model of its own with the installed elgen and link it.
cmake_minimum_required(VERSION 3.20)
project(elgen_external_user LANGUAGES CXX)
find_package(elgen REQUIRED)
elgen_add_model(user_pendulum MODEL ${CMAKE_CURRENT_SOURCE_DIR}/user_pendulum.toml)
add_executable(pendulum_user main.cpp)
target_link_libraries(pendulum_user PRIVATE user_pendulum)
# A simulator with elsim's command line for the user's model (what elgen worksheet runs).
elgen_add_simulator(user_simulator MODELS user_pendulum)
