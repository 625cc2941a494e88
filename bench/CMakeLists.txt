# Benchmarks (not part of the test suite): scripts/bench builds and runs them.
find_package(benchmark REQUIRED)

# Planar chains of N = 2..10 point masses, written as model files at configure time.
set(chain_targets "")
foreach(N RANGE 2 12)
  set(text "name = \"chain${N}\"\ntitle = \"Planar chain of ${N} point masses\"\n\n[parameters]\ng = 9.8\n")
  foreach(i RANGE 1 ${N})
    string(APPEND text "m${i} = 1.0\nl${i} = 1.0\n")
  endforeach()
  string(APPEND text "\n[coordinates]\n")
  foreach(i RANGE 1 ${N})
    string(APPEND text "theta${i} = { initial = 0.${i}, velocity = 0.0 }\n")
  endforeach()
  set(x "")
  set(z "")
  foreach(i RANGE 1 ${N})
    if(i EQUAL 1)
      set(x "l1*sin(theta1)")
      set(z "-l1*cos(theta1)")
    else()
      set(x "${x} + l${i}*sin(theta${i})")
      set(z "${z} - l${i}*cos(theta${i})")
    endif()
    string(APPEND text "\n[[body]]\nmass = \"m${i}\"\nposition = [\"${x}\", \"${z}\"]\n")
  endforeach()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/models/chain${N}.toml "${text}")
  elgen_add_model(bench_chain${N} MODEL ${CMAKE_CURRENT_BINARY_DIR}/models/chain${N}.toml
                  OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
  list(APPEND chain_targets bench_chain${N})
endforeach()

add_executable(bench_rhs rhs_bench.cpp)
target_link_libraries(bench_rhs PRIVATE benchmark::benchmark elgen_model_orthogonal_pendulum ${chain_targets})
target_compile_options(bench_rhs PRIVATE -O3 -march=native)

# Benchmark 2: work against precision, elgen's integrators and Boost.Odeint's (header-only).
find_package(Boost REQUIRED)
add_executable(bench_integration integration_bench.cpp)
target_link_libraries(bench_integration PRIVATE benchmark::benchmark Boost::boost elgen_model_orthogonal_pendulum)
target_compile_options(bench_integration PRIVATE -O3 -march=native)

# Benchmark 3: events, elgen against Odeint with a hand-made event loop and SUNDIALS CVODE.
find_library(SUNDIALS_CVODE sundials_cvode REQUIRED)
find_library(SUNDIALS_NVECSERIAL sundials_nvecserial REQUIRED)
find_library(SUNDIALS_FIXEDPOINT sundials_sunnonlinsolfixedpoint REQUIRED)
add_executable(bench_events events_bench.cpp)
target_link_libraries(bench_events PRIVATE benchmark::benchmark Boost::boost elgen_model_furze_pivot
  ${SUNDIALS_CVODE} ${SUNDIALS_NVECSERIAL} ${SUNDIALS_FIXEDPOINT})
target_compile_options(bench_events PRIVATE -O3 -march=native)

# Benchmark 8: the cost of contact with 1, 2 and 4 stops held against free flight.
elgen_add_model(bench_shelf_balls MODEL ${CMAKE_CURRENT_SOURCE_DIR}/models/shelf_balls.toml
                OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_executable(bench_contact contact_bench.cpp)
target_link_libraries(bench_contact PRIVATE bench_shelf_balls)
target_compile_options(bench_contact PRIVATE -O3 -march=native)

# Benchmark 4: derivation and code generation in process (SymPy's side: bench/peers/).
add_executable(bench_derive derive_bench.cpp)
target_link_libraries(bench_derive PRIVATE benchmark::benchmark elgen::core)
target_compile_definitions(bench_derive PRIVATE ELGEN_BENCH_MODELS="${CMAKE_CURRENT_BINARY_DIR}/models")

# Benchmark 6: a variational step (tangent.hpp) against a plain step.
add_executable(bench_tangent tangent_bench.cpp)
target_link_libraries(bench_tangent PRIVATE elgen::runtime elgen_model_simple_pendulum elgen_model_double_pendulum
  elgen_model_furze_pivot_impact elgen_model_planar_chain)
target_compile_options(bench_tangent PRIVATE -O3 -march=native)

# Benchmark 9: a branch of periodic orbits against separate orbit searches.
elgen_add_model(bench_table_ball MODEL ${PROJECT_SOURCE_DIR}/tests/models/table_ball.toml LINEARIZATION
                OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_executable(bench_branch branch_bench.cpp)
target_link_libraries(bench_branch PRIVATE bench_table_ball)
target_compile_options(bench_branch PRIVATE -O3 -march=native)
