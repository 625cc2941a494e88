#pragma once
// Dense linear algebra on small matrices of any size, compiled once into the runtime library:
// Eigen's eigenvalue and least-squares solvers cost seconds to compile per instantiation, which
// every model compiled at run time (elsim PATH.toml) would pay again.

#include <complex>
#include <vector>

namespace elgen::runtime {

// The eigenvalues of the n x n matrix a (column-major).
std::vector<std::complex<double>> eigenvalues(const double* a, int n);

// For each of `values`, the eigenvector of the n x n matrix a whose eigenvalue is nearest to it,
// scaled so that its component of largest modulus is 1 (which fixes its phase).
std::vector<std::vector<std::complex<double>>> eigenvectors_for(const double* a, int n,
                                                                const std::vector<std::complex<double>>& values);

// The eigenvalues of the symmetric n x n matrix a, in increasing order (Eigen's self-adjoint
// solver: its fixed-size instantiation for a 2 x 2 mass matrix alone took 3 s to compile).
std::vector<double> symmetric_eigenvalues(const double* a, int n);

// The minimum-norm least-squares solution x of A x = b (A n x n, column-major), by a complete
// orthogonal decomposition: defined where A is singular too.
std::vector<double> least_squares_solve(const double* a, const double* b, int n);

}  // namespace elgen::runtime
