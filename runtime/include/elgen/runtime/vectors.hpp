#pragma once
// State vectors of compile-time or run-time size, and sums whose rounding does not depend on
// which. A generated model's state is a fixed-size Eigen vector; a model loaded at run time
// (erased_model.hpp) has its sizes at run time, within a fixed capacity (no allocation either
// way). Eigen's vectorized reductions sum in an order that depends on whether the size is known
// at compile time, so the runtime's sums are written out in index order: a model loaded at run
// time gives exactly a built-in model's bits.

#include <Eigen/Core>
#include <type_traits>

namespace elgen::runtime {

// An Eigen column vector of `extent` entries (Eigen::Dynamic: at most max_extent, no allocation).
template <int extent, int max_extent = extent>
using column = Eigen::Matrix<double, extent, 1, Eigen::ColMajor, max_extent, 1>;

// A System's state vector: System::dimension entries, or Eigen::Dynamic within
// System::max_dimension (when the System declares one).
template <class System, class = void>
struct max_dimension_of {
  static constexpr int value = System::dimension;
};
template <class System>
struct max_dimension_of<System, std::void_t<decltype(System::max_dimension)>> {
  static constexpr int value = System::max_dimension;
};
template <class System>
using state_vector = column<System::dimension, max_dimension_of<System>::value>;

// The first and the last m entries of v, for an extent n that is m or Eigen::Dynamic (a
// fixed-size block when n is known).
template <int n, class V>
auto leading(V& v, [[maybe_unused]] int m) {
  if constexpr (n == Eigen::Dynamic)
    return v.head(m);
  else
    return v.template head<n>();
}
template <int n, class V>
auto trailing(V& v, [[maybe_unused]] int m) {
  if constexpr (n == Eigen::Dynamic)
    return v.tail(m);
  else
    return v.template tail<n>();
}

// Zero for a fixed size; empty (sized by its first assignment) for a run-time size.
template <class V>
V initial_vector() {
  if constexpr (V::SizeAtCompileTime == Eigen::Dynamic)
    return V();
  else
    return V::Zero();
}

// sum_i a_i b_i, in index order.
template <class A, class B>
double ordered_dot(const A& a, const B& b) {
  double s = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) s += a.coeff(i) * b.coeff(i);
  return s;
}

// sum_i x_i^2 of an expression (evaluated once per entry), in index order.
template <class X>
double ordered_squares(const X& x) {
  double s = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double v = x.coeff(i);
    s += v * v;
  }
  return s;
}

}  // namespace elgen::runtime
