// Benchmark 1 of the performance issue: one evaluation of the first-order right-hand side,
// generated against a careful hand-written implementation with the same arithmetic (M and f,
// then Cramer's rule for the orthogonal double pendulum and LDLT for the chains), both reading
// their parameters from memory at every evaluation (DoNotOptimize: no constant folding) and
// every state component moving between evaluations (no sine hoisted out of the loop). The
// hand-written code calls libm's sin and cos; the generated code its own (within 1 ulp, tested
// in tests/trig_test.cpp), which is part of what is measured.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "chain10.hpp"
#include "chain2.hpp"
#include "chain3.hpp"
#include "chain4.hpp"
#include "chain5.hpp"
#include "chain6.hpp"
#include "chain7.hpp"
#include "chain8.hpp"
#include "chain9.hpp"
#include "elgen/runtime/system.hpp"
#include "orthogonal_pendulum.hpp"

namespace {

template <class Model>
void generated(benchmark::State& state) {
  using system_t = elgen::runtime::lagrangian_system<Model>;
  system_t s;
  benchmark::DoNotOptimize(s.p);  // parameters in memory, read by every evaluation
  typename system_t::vector y, dy;
  for (std::size_t i = 0; i < Model::n_state; ++i)
    y[static_cast<Eigen::Index>(i)] = 0.1 + 0.05 * static_cast<double>(i);
  for (auto _ : state) {
    s(0.0, y, dy);
    benchmark::DoNotOptimize(dy);
    benchmark::ClobberMemory();
    y.array() += 1e-12;  // every component moves: nothing is loop-invariant
  }
}

// Hand-written: (5.3)/(5.4) solved by Cramer's rule, the parameters read like the generated
// code's (g, m1, m2, l1, l2), not compile-time constants the compiler could fold.
void hand_orthogonal(benchmark::State& state) {
  auto p = elgen::models::orthogonal_pendulum::default_parameters;
  benchmark::DoNotOptimize(p);
  Eigen::Vector4d y(0.1, 0.15, 0.2, 0.25), dy;
  for (auto _ : state) {
    const double g = p[0], m1 = p[1], m2 = p[2], l1 = p[3], l2 = p[4];
    const double s1 = std::sin(y[0]), c1 = std::cos(y[0]), s2 = std::sin(y[1]), c2 = std::cos(y[1]);
    const double a11 = (m1 + m2) * l1 * l1, a12 = m2 * l1 * l2 * s1 * s2, a22 = m2 * l2 * l2;
    const double b1 = -m2 * l1 * l2 * s1 * c2 * y[3] * y[3] - (m1 + m2) * g * l1 * s1;
    const double b2 = -m2 * l1 * l2 * c1 * s2 * y[2] * y[2] - m2 * g * l2 * s2;
    const double det = a11 * a22 - a12 * a12;
    dy << y[2], y[3], (b1 * a22 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det;
    benchmark::DoNotOptimize(dy);
    benchmark::ClobberMemory();
    y.array() += 1e-12;
  }
}

// Hand-written chain, for any masses and lengths read at run time like the generated code's
// parameters (g, m1, l1, m2, l2, ...): M_ij = l_i l_j cos(θi − θj) Σ_{k ≥ max(i,j)} m_k,
// f_i = −l_i Σ_j l_j sin(θi − θj) θj'² Σ_{k ≥ max(i,j)} m_k − g l_i sin θi Σ_{k ≥ i} m_k,
// with the angle differences from one sin/cos per angle, then the same LDLT solve.
template <int N>
void hand_chain_rhs(const double* p, const Eigen::Matrix<double, 2 * N, 1>& y, Eigen::Matrix<double, 2 * N, 1>& dy) {
  const double g = p[0];
  double l[N], tail[N], s[N], c[N], w2[N];
  for (int i = 0; i < N; ++i) l[i] = p[2 + 2 * i];
  tail[N - 1] = p[1 + 2 * (N - 1)];
  for (int i = N - 2; i >= 0; --i) tail[i] = tail[i + 1] + p[1 + 2 * i];
  for (int i = 0; i < N; ++i) s[i] = std::sin(y[i]), c[i] = std::cos(y[i]), w2[i] = y[N + i] * y[N + i];
  Eigen::Matrix<double, N, N> M;
  Eigen::Matrix<double, N, 1> f;
  for (int i = 0; i < N; ++i) {
    M(i, i) = l[i] * l[i] * tail[i];
    double fi = -g * s[i] * tail[i];
    for (int j = 0; j < N; ++j) {
      if (j == i) continue;
      const double mt = l[j] * tail[std::max(i, j)];
      if (j > i) M(i, j) = M(j, i) = l[i] * mt * (c[i] * c[j] + s[i] * s[j]);
      fi -= mt * (s[i] * c[j] - c[i] * s[j]) * w2[j];
    }
    f[i] = l[i] * fi;
  }
  dy.template head<N>() = y.template tail<N>();
  dy.template tail<N>() = M.ldlt().solve(f);
}

template <int N, class Model>
void hand_chain(benchmark::State& state) {
  Eigen::Matrix<double, 2 * N, 1> y, dy;
  for (int i = 0; i < 2 * N; ++i) y[i] = 0.1 + 0.05 * i;
  auto p = Model::default_parameters;
  benchmark::DoNotOptimize(p);
  for (auto _ : state) {
    hand_chain_rhs<N>(p.data(), y, dy);
    benchmark::DoNotOptimize(dy);
    benchmark::ClobberMemory();
    y.array() += 1e-12;
  }
}

}  // namespace

BENCHMARK(generated<elgen::models::orthogonal_pendulum>)->Name("rhs/orthogonal_pendulum/generated");
BENCHMARK(hand_orthogonal)->Name("rhs/orthogonal_pendulum/hand");
#define CHAIN(N)                                                                    \
  BENCHMARK(generated<elgen::models::chain##N>)->Name("rhs/chain" #N "/generated"); \
  BENCHMARK(hand_chain<N, elgen::models::chain##N>)->Name("rhs/chain" #N "/hand");
CHAIN(2)
CHAIN(3)
CHAIN(4)
CHAIN(5)
CHAIN(6)
CHAIN(7)
CHAIN(8)
CHAIN(9)
CHAIN(10)

BENCHMARK_MAIN();
