#include "elgen/runtime/complementarity.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace elgen::runtime {

namespace {

constexpr int cap = max_complementarity_size;
using matrix = std::array<double, cap * cap>;
using vector = std::array<double, cap>;

// A pivot this small relative to the largest diagonal entry is a dependent row.
constexpr double dependent_pivot = 1e-12;
// Conditions that hold up to this much of the problem's scale hold.
constexpr double slack = 1e-10;

// The rows `rows` (count c) of A x + b, with x nonzero only in those rows.
void subproblem(const double* A, const double* b, int m, const int* rows, int c, double* As, double* bs) {
  for (int j = 0; j < c; ++j) {
    bs[j] = b[rows[j]];
    for (int i = 0; i < c; ++i) As[i + c * j] = A[rows[i] + m * rows[j]];
  }
}

double largest_magnitude(const double* v, int count) {
  double s = 0;
  for (int i = 0; i < count; ++i) s = std::max(s, std::abs(v[i]));
  return s;
}

// Whether x (nonzero in `mask`) satisfies the conditions up to `tolerance`.
bool complementary(const double* A, const double* b, int m, const double* x, unsigned mask, double tolerance) {
  const double x_tolerance = slack * largest_magnitude(x, m);
  for (int i = 0; i < m; ++i) {
    double w = b[i];
    for (int j = 0; j < m; ++j) w += A[i + m * j] * x[j];
    if (mask & (1u << i)) {
      if (x[i] < -x_tolerance || std::abs(w) > tolerance) return false;
    } else if (w < -tolerance) {
      return false;
    }
  }
  return true;
}

// The x of the set `mask`: A_HH x_H = -b_H, zero elsewhere.
void solve_set(const double* A, const double* b, int m, unsigned mask, double* x, bool symmetric) {
  std::array<int, cap> rows{};
  int c = 0;
  for (int i = 0; i < m; ++i)
    if (mask & (1u << i)) rows[c++] = i;
  matrix As{};
  vector bs{}, xs{};
  subproblem(A, b, m, rows.data(), c, As.data(), bs.data());
  solve_held(As.data(), bs.data(), c, xs.data(), symmetric);
  std::fill(x, x + m, 0.0);
  for (int j = 0; j < c; ++j) x[rows[j]] = xs[j];
}

// The next larger set with as many members (Gosper's hack).
unsigned next_of_same_size(unsigned v) {
  const unsigned t = v | (v - 1);
  return (t + 1) | (((~t & -~t) - 1) >> (__builtin_ctz(v) + 1));
}

// A x = -b by elimination with complete pivoting; a pivot below dependent_pivot times the
// largest entry ends the elimination, and the remaining unknowns are zero.
void solve_general(const double* A, const double* b, int m, double* x) {
  matrix U{};
  vector r{};
  std::array<int, cap> column{};
  double largest = 0;
  for (int i = 0; i < m; ++i) {
    r[i] = -b[i];
    column[i] = i;
    for (int j = 0; j < m; ++j) {
      U[i + cap * j] = A[i + m * j];
      largest = std::max(largest, std::abs(A[i + m * j]));
    }
  }
  int rank = 0;
  for (; rank < m; ++rank) {
    int pr = rank, pc = rank;
    for (int i = rank; i < m; ++i)
      for (int j = rank; j < m; ++j)
        if (std::abs(U[i + cap * j]) > std::abs(U[pr + cap * pc])) pr = i, pc = j;
    if (!(std::abs(U[pr + cap * pc]) > dependent_pivot * largest)) break;
    for (int j = 0; j < m; ++j) std::swap(U[rank + cap * j], U[pr + cap * j]);
    std::swap(r[rank], r[pr]);
    for (int i = 0; i < m; ++i) std::swap(U[i + cap * rank], U[i + cap * pc]);
    std::swap(column[rank], column[pc]);
    for (int i = rank + 1; i < m; ++i) {
      const double f = U[i + cap * rank] / U[rank + cap * rank];
      for (int j = rank; j < m; ++j) U[i + cap * j] -= f * U[rank + cap * j];
      r[i] -= f * r[rank];
    }
  }
  vector y{};
  for (int i = rank - 1; i >= 0; --i) {
    double s = r[i];
    for (int j = i + 1; j < rank; ++j) s -= U[i + cap * j] * y[j];
    y[i] = s / U[i + cap * i];
  }
  std::fill(x, x + m, 0.0);
  for (int i = 0; i < rank; ++i) x[column[i]] = y[i];
}

}  // namespace

void solve_held(const double* A, const double* b, int m, double* x, bool symmetric) {
  if (!symmetric) {
    solve_general(A, b, m, x);
    return;
  }
  matrix L{};
  vector d{};
  std::array<bool, cap> dropped{};
  double largest = 0;
  for (int i = 0; i < m; ++i) largest = std::max(largest, std::abs(A[i + m * i]));
  for (int j = 0; j < m; ++j) {
    double dj = A[j + m * j];
    for (int k = 0; k < j; ++k)
      if (!dropped[k]) dj -= L[j + cap * k] * L[j + cap * k] * d[k];
    dropped[j] = !(dj > dependent_pivot * largest);
    d[j] = dropped[j] ? 0.0 : dj;
    for (int i = j + 1; i < m; ++i) {
      if (dropped[j]) {
        L[i + cap * j] = 0;
        continue;
      }
      double s = A[i + m * j];
      for (int k = 0; k < j; ++k)
        if (!dropped[k]) s -= L[i + cap * k] * L[j + cap * k] * d[k];
      L[i + cap * j] = s / dj;
    }
  }
  vector y{};
  for (int i = 0; i < m; ++i) {
    y[i] = -b[i];
    for (int k = 0; k < i; ++k) y[i] -= L[i + cap * k] * y[k];
  }
  for (int i = 0; i < m; ++i) y[i] = dropped[i] ? 0.0 : y[i] / d[i];
  for (int i = m - 1; i >= 0; --i) {
    for (int k = i + 1; k < m; ++k) y[i] -= L[k + cap * i] * y[k];
    if (dropped[i]) y[i] = 0.0;
  }
  std::copy(y.begin(), y.begin() + m, x);
}

bool solve_complementarity(const double* A, const double* b, int m, double* x, bool symmetric) {
  std::fill(x, x + m, 0.0);
  if (m <= 0) return true;
  if (m > cap) return false;
  double largest_A = 0;
  for (int i = 0; i < m * m; ++i) largest_A = std::max(largest_A, std::abs(A[i]));
  const double tiny = std::numeric_limits<double>::min();
  vector candidate{};
  for (int size = 0; size <= m; ++size) {
    const unsigned last = 1u << m;
    for (unsigned mask = size == 0 ? 0u : (1u << size) - 1; mask < last;
         mask = size == 0 ? last : next_of_same_size(mask)) {
      solve_set(A, b, m, mask, candidate.data(), symmetric);
      const double scale = largest_magnitude(b, m) + largest_A * largest_magnitude(candidate.data(), m);
      if (complementary(A, b, m, candidate.data(), mask, slack * scale + tiny)) {
        for (int i = 0; i < m; ++i) x[i] = std::max(candidate[i], 0.0);
        return true;
      }
    }
  }
  return false;
}

}  // namespace elgen::runtime
