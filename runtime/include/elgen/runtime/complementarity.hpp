#pragma once
// The linear complementarity problem of contacts and of simultaneous impacts, for the few stops
// of a mechanical model (at most max_complementarity_size at once):
//   find x >= 0 with w = A x + b >= 0 and x_i w_i = 0 for every i,
// where A = S G M^-1 G^T S is symmetric positive semidefinite (G: the stops' gradients, S their
// allowed sides; A is singular where stops are redundant, e.g. two guards along one normal).
// For contact forces b is the free motion's normal acceleration towards the allowed sides; for
// impulses, (1 + e) times the normal velocity before the impact (Newton's law per stop).
// Compiled once into the runtime library: it runs only where contacts begin, end or impacts
// coincide, never per integration step.

namespace elgen::runtime {

inline constexpr int max_complementarity_size = 16;

// A solution x (m entries) found by enumerating the sets of positive entries, fewest first (so
// that a redundant stop carries nothing where another carries its load), each solved exactly.
// False when no set satisfies the conditions within rounding (then x is zero): the problem is
// infeasible, which a positive semidefinite A with the b of a mechanical model never makes it.
// A need not be symmetric (`symmetric` false: a stop held by its reset's own law, whose
// direction is not M^-1 G^T); the sets are then solved by elimination with complete pivoting.
bool solve_complementarity(const double* A, const double* b, int m, double* x, bool symmetric = true);

// A x = -b for symmetric positive semidefinite A (column-major, m x m): an LDL^T factorization
// whose pivots at the rounding level of the largest are dropped (their x_i = 0), so a redundant
// row adds nothing; then the residual is the rounding error where b is in A's range.
// With `symmetric` false, any square A: Gaussian elimination with complete pivoting, the pivots
// at the rounding level of the largest dropped alike.
void solve_held(const double* A, const double* b, int m, double* x, bool symmetric = true);

}  // namespace elgen::runtime
