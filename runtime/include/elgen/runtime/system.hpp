#pragma once
// The first-order system y' = (q_dot, q_ddot) of a generated model: q_ddot from the generated
// closed form when there is one, else M q_ddot = f solved by an LDL^T factorization on fixed-size
// matrices (no allocation, no virtual call).
//
// The runtime reads a model through `system.model`: for a generated model an empty object whose
// members are the generated header's static ones (calls are direct and inlined); for a model
// loaded at run time (erased_model.hpp) a table of the same names holding function pointers and
// sizes, so that the runtime is compiled once for every such model. shape<Model> gives the
// compile-time extents: a generated model's sizes, or Eigen::Dynamic within fixed capacities
// (no allocation either way).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <type_traits>
#include <vector>

#include "elgen/runtime/complementarity.hpp"
#include "elgen/runtime/dense_algebra.hpp"
#include "elgen/runtime/erased_model.hpp"
#include "elgen/runtime/vectors.hpp"

namespace elgen::runtime {

// A model type declares `static constexpr bool runtime_sizes = true` when its sizes and functions
// are data (erased_model).
template <class Model, class = void>
struct has_runtime_sizes : std::false_type {};
template <class Model>
struct has_runtime_sizes<Model, std::void_t<decltype(Model::runtime_sizes)>>
    : std::bool_constant<Model::runtime_sizes> {};

// Compile-time extents: n (coordinates) and dimension (state) as Eigen extents, with their
// capacities; the per-control, per-parameter and per-event arrays' lengths (a generated model's
// own sizes, or erased_model.hpp's capacities, of which the first model.n_... are used).
template <class Model, bool = has_runtime_sizes<Model>::value>
struct shape {
  static constexpr bool dynamic = false;
  static constexpr int n = static_cast<int>(Model::n_coordinates), max_n = n;
  static constexpr int dimension = 2 * n, max_dimension = dimension;
  static constexpr std::size_t controls = Model::n_controls, parameters = Model::n_parameters, events = Model::n_events;
  static constexpr bool may_have_accelerations = Model::has_accelerations;
};
template <class Model>
struct shape<Model, true> {
  static constexpr bool dynamic = true;
  static constexpr int n = Eigen::Dynamic, max_n = erased_max_coordinates;
  static constexpr int dimension = Eigen::Dynamic, max_dimension = 2 * erased_max_coordinates;
  static constexpr std::size_t controls = erased_max_controls, parameters = erased_max_parameters,
                               events = erased_max_events;
  static constexpr bool may_have_accelerations = true;
};

// Solves with a symmetric positive definite n x n matrix: M = L D L^T without pivoting (stable
// for SPD matrices, and about twice as fast as Eigen's pivoting LDLT for the small fixed sizes of
// mechanical models); a matrix that is not numerically positive definite falls back to the
// pivoting LDLT. A division when n = 1. n may be Eigen::Dynamic (at most max_n).
template <int n, int max_n = n>
class spd_solver {
 public:
  using matrix = Eigen::Matrix<double, n, n, Eigen::ColMajor, max_n, max_n>;
  using vector = column<n, max_n>;
  // (Always inlined: where a caller grows, as the right-hand side does with its contact branch,
  // GCC would otherwise call them, 8% more instructions in a free-flight step of four balls.)
  [[gnu::always_inline]] explicit spd_solver(const matrix& M) : A_(M) {
    const int m = size();
    if (m == 1) return;
    for (int j = 0; j < m && !pivoting_; ++j) {
      double d = A_(j, j);
      for (int k = 0; k < j; ++k) d -= A_(j, k) * A_(j, k) * A_(k, k);
      if (!(d > 0)) {
        pivoting_ = true;
        break;
      }
      A_(j, j) = d;
      const double inverse = 1.0 / d;
      for (int i = j + 1; i < m; ++i) {
        double s = A_(i, j);
        for (int k = 0; k < j; ++k) s -= A_(i, k) * A_(j, k) * A_(k, k);
        A_(i, j) = s * inverse;
      }
    }
    if (pivoting_) ldlt_.emplace(M);
  }
  [[gnu::always_inline]] vector solve(const vector& b) const {
    const int m = size();
    if (m == 1) return b / A_(0, 0);
    if (pivoting_) return ldlt_->solve(b);
    vector x = b;
    substitute(x);
    return x;
  }
  // solve(a) and solve(b) in one pass (the same operations on each, so the same results).
  [[gnu::always_inline]] void solve(const vector& a, const vector& b, vector& x, vector& y) const {
    if (size() == 1 || pivoting_) {
      x = solve(a);
      y = solve(b);
      return;
    }
    x = a;
    y = b;
    substitute(x, y);
  }

 private:
  // Each of xs := M^-1 xs by L, D and L^T, the columns side by side in each loop.
  template <class... V>
  [[gnu::always_inline]] void substitute(V&... xs) const {
    const int m = size();
    for (int i = 0; i < m; ++i)
      for (int k = 0; k < i; ++k) ((xs[i] -= A_(i, k) * xs[k]), ...);
    for (int i = 0; i < m; ++i) ((xs[i] /= A_(i, i)), ...);
    for (int i = m - 1; i >= 0; --i)
      for (int k = i + 1; k < m; ++k) ((xs[i] -= A_(k, i) * xs[k]), ...);
  }
  int size() const {
    if constexpr (n == Eigen::Dynamic)
      return static_cast<int>(A_.rows());
    else
      return n;
  }
  matrix A_;                                 // L below the diagonal, D on it
  std::optional<Eigen::LDLT<matrix>> ldlt_;  // only when needed
  bool pivoting_ = false;
};

// Where the runtime reads the model: a generated model's static members through an empty object
// (no storage), or an erased model's table (its data).
template <class Model, bool = shape<Model>::dynamic>
struct model_access {
  static constexpr Model model{};
};
template <class Model>
struct model_access<Model, true> {
  Model model{};
};

template <class Model>
struct lagrangian_system : model_access<Model> {
  using model_type = Model;
  using shape_t = shape<Model>;
  static constexpr int n = shape_t::n, max_n = shape_t::max_n;
  static constexpr int dimension = shape_t::dimension, max_dimension = shape_t::max_dimension;
  using vector = column<dimension, max_dimension>;
  using coordinates = column<n, max_n>;
  using matrix = Eigen::Matrix<double, n, n, Eigen::ColMajor, max_n, max_n>;
  using parameters = std::array<double, shape_t::parameters>;
  using controls = std::array<double, shape_t::controls>;
  using model_access<Model>::model;

  parameters p = initial_parameters();
  controls u = initial_controls();

  // A finite-time control move from `from` to `to` over [t0, t0 + duration], along the quintic
  // smoothstep S(s) = 10 s^3 − 15 s^4 + 6 s^5 (zero rate and acceleration at both ends).
  struct control_move {
    bool active = false;
    double t0 = 0, duration = 1;
    controls from{}, to{};
  };
  control_move move;

  // Sizes (constants for a generated model).
  int coordinate_count() const { return static_cast<int>(model.n_coordinates); }
  int state_size() const { return 2 * coordinate_count(); }
  vector zero_state() const { return vector::Zero(state_size()); }
  coordinates zero_coordinates() const { return coordinates::Zero(coordinate_count()); }
  matrix zero_matrix() const { return matrix::Zero(coordinate_count(), coordinate_count()); }
  // Of the model's sizes, for the generated functions to fill (their entries unspecified).
  matrix new_matrix() const {
    if constexpr (shape_t::dynamic)
      return matrix(coordinate_count(), coordinate_count());
    else
      return matrix();
  }
  vector new_state() const {
    if constexpr (shape_t::dynamic)
      return vector(state_size());
    else
      return vector();
  }
  coordinates new_coordinates() const {
    if constexpr (shape_t::dynamic)
      return coordinates(coordinate_count());
    else
      return coordinates();
  }

  // The controls and their first two derivatives at t (constant when no move is active), and
  // their third when asked (a rope's force during a move reads u_ddot: its rate reads the jerk).
  void controls_at(double t, controls& value, controls& rate, controls& acceleration, controls* jerk = nullptr) const {
    if (!move.active) {
      value = u;
      rate.fill(0.0);
      acceleration.fill(0.0);
      if (jerk) jerk->fill(0.0);
      return;
    }
    const double s = std::clamp((t - move.t0) / move.duration, 0.0, 1.0);
    const double d = move.duration;
    const double S = s * s * s * (10 + s * (-15 + 6 * s));
    const double dS = 30 * s * s * (1 - s) * (1 - s) / d;
    const double ddS = 60 * s * (1 - s) * (1 - 2 * s) / (d * d);
    const double dddS = 60 * (1 + s * (-6 + 6 * s)) / (d * d * d);
    for (std::size_t c = 0; c < model.n_controls; ++c) {
      const double delta = move.to[c] - move.from[c];
      value[c] = move.from[c] + delta * S;
      rate[c] = delta * dS;
      acceleration[c] = delta * ddS;
      if (jerk) (*jerk)[c] = delta * dddS;
    }
  }

  // Persistent contact with stops (after impacts accumulated): the guards of the held events are
  // held at zero by forces lambda_i, q_ddot = M^-1 f + sum_i D_i lambda_i, G_i q_ddot +
  // curvature_i = 0, with D_i = M^-1 G_i^T for an impact (forces along the gradients) and the
  // reset's own direction for a reset (stop_direction). Each held stop has an allowed side s_i;
  // its force pushes there (s_i lambda_i > 0) while the contact holds.
  struct contact_state {
    std::size_t count = 0;  // held stops, in the order they began
    std::array<std::size_t, max_complementarity_size> events{};
    std::array<int, max_complementarity_size> sides{};
    bool active() const { return count > 0; }
    bool holds(std::size_t k) const { return index_of(k) < count; }
    std::size_t index_of(std::size_t k) const {
      std::size_t i = 0;
      while (i < count && events[i] != k) ++i;
      return i;
    }
    int side_of(std::size_t k) const { return holds(k) ? sides[index_of(k)] : 0; }
    void hold(std::size_t k, int side) {
      if (holds(k) || count == events.size()) return;
      events[count] = k;
      sides[count++] = side;
    }
    void release(std::size_t k) {
      const std::size_t i = index_of(k);
      if (i >= count) return;
      for (std::size_t j = i + 1; j < count; ++j) {
        events[j - 1] = events[j];
        sides[j - 1] = sides[j];
      }
      --count;
    }
    void clear() { count = 0; }
  };
  contact_state contact;
  using contact_forces = std::array<double, max_complementarity_size>;

  // What a solve for the held forces found (the held stops in contact.events' order), kept for
  // their rates (held_force_rates): M and f, the free accelerations M^-1 f, each stop's gradient
  // G_i (towards +g) and direction D_i, the coupling A_ij = G_i D_j and the forces.
  struct held_solution {
    matrix M;
    coordinates f, free;
    std::array<coordinates, max_complementarity_size> G, w;
    std::array<double, max_complementarity_size * max_complementarity_size> A;  // (c x c, column-major)
    contact_forces lambda{}, curvature{};
    bool symmetric = true;  // every D_i = M^-1 G_i^T (impacts)
  };

  // The sum of the held stops' lambda at (t, y) (one stop: its lambda); writes the constrained
  // accelerations and each stop's lambda (in contact.events' order) when asked, and what the
  // solve found when asked (`solution`). (During a finite-time move: with the controls where the
  // move has them, M and f of the moving controls, and each stop's curvature with their rates: a
  // stop on a control moves.) The solves with M go two right-hand sides at a time.
  double contact_force(double t, const vector& y, coordinates* q_ddot = nullptr, contact_forces* each = nullptr,
                       held_solution* solution = nullptr) const {
    controls_now c;
    controls_at(t, c.value, c.rate, c.acceleration);
    matrix M = new_matrix();
    coordinates f = new_coordinates();
    mass_matrix_and_forcing(t, y, c, M, f);
    const spd_solver<n, max_n> solver(M);
    if (solution) {
      solution->M = M;
      solution->f = f;
    }
    if (contact.count <= 1) {
      coordinates G = zero_coordinates();
      double gamma = 0;
      if constexpr (shape_t::events > 0) {
        model.guard_gradient(contact.events[0], t, y.data(), c.value.data(), p.data(), G.data());
        gamma = model.guard_curvature(contact.events[0], t, y.data(), c.value.data(), p.data(), c.rate.data(),
                                      c.acceleration.data());
      }
      coordinates free = new_coordinates(), impulse = new_coordinates();
      solver.solve(f, G, free, impulse);
      const coordinates w = stop_direction(contact.events[0], t, y, G, impulse);
      const double A = ordered_dot(G, w);
      const double lambda = -(gamma + ordered_dot(G, free)) / A;
      if (q_ddot) *q_ddot = free + lambda * w;
      if (each) (*each)[0] = lambda;
      if (solution) {
        solution->free = free;
        solution->G[0] = G;
        solution->w[0] = w;
        solution->A[0] = A;
        solution->lambda[0] = lambda;
        solution->curvature[0] = gamma;
        solution->symmetric = !reset_law(contact.events[0]);
      }
      return lambda;
    }
    if (solution) return held_forces(t, y, c, solver, f, q_ddot, each, *solution);
    held_solution work;
    return held_forces(t, y, c, solver, f, q_ddot, each, work);
  }

  // Each held stop's dlambda_i/dt at (t, y) along the motion dy (the state's rate in contact),
  // given the solve there (`now`). For impacts, by differentiating G_i q_ddot + curvature_i = 0:
  //   A dlambda = -(db + dA lambda),  db_i = dcurvature_i + dG_i free + w_i (df - dM free),
  //   dA_ij = dG_i w_j + w_i dG_j - w_i dM w_j   (w_i = M^-1 G_i^T, d(M^-1) = -M^-1 dM M^-1),
  // with dM, df, dG_i and dcurvature_i the changes of M, f, G_i and curvature_i a step h along
  // the motion, over h: one evaluation of the model and no factorization. For a stop held by its
  // reset's law (D_i is not M^-1 G_i^T), the forces' own difference over h.
  void held_force_rates(double t, const vector& y, const vector& dy, const held_solution& now,
                        contact_forces& rate) const {
    const double h = 1e-7 * std::max(1.0, std::abs(t));
    const std::size_t count = contact.count;
    if (!now.symmetric) {
      contact_forces ahead{};
      contact_force(t + h, y + h * dy, nullptr, &ahead);
      for (std::size_t i = 0; i < count; ++i) rate[i] = (ahead[i] - now.lambda[i]) / h;
      return;
    }
    const held_changes d = changes_ahead(t + h, y + h * dy, now);
    contact_forces rhs{};  // db + dA lambda, both as changes over the step (divided by h at the end)
    const coordinates df_free = d.f - d.M * now.free;
    for (std::size_t i = 0; i < count; ++i) {
      rhs[i] = d.curvature[i] + ordered_dot(d.G[i], now.free) + ordered_dot(now.w[i], df_free);
      const coordinates dM_wi = d.M * now.w[i];
      for (std::size_t j = 0; j < count; ++j)
        rhs[i] += (ordered_dot(d.G[i], now.w[j]) + ordered_dot(now.w[i], d.G[j]) - ordered_dot(dM_wi, now.w[j])) *
                  now.lambda[j];
    }
    if (count == 1) {
      rate[0] = -rhs[0] / (now.A[0] * h);
      return;
    }
    solve_held(now.A.data(), rhs.data(), static_cast<int>(count), rate.data(), true);
    for (std::size_t i = 0; i < count; ++i) rate[i] /= h;
  }

  void operator()(double t, const vector& y, vector& dydt) const {
    const int m = coordinate_count();
    if constexpr (shape_t::dynamic) dydt.resize(y.size());
    leading<n>(dydt, m) = trailing<n>(y, m);
    if constexpr (shape_t::events > 0) {  // only an impact event can leave the system sticking
      if (contact.active()) {
        coordinates q_ddot;
        contact_force(t, y, &q_ddot);
        trailing<n>(dydt, m) = q_ddot;
        return;
      }
    }
    if (shape_t::controls > 0 && move.active) {
      controls_now c;
      controls_at(t, c.value, c.rate, c.acceleration);
      matrix M = new_matrix();
      coordinates f = new_coordinates();
      mass_matrix_and_forcing(t, y, c, M, f);
      trailing<n>(dydt, m) = spd_solver<n, max_n>(M).solve(f);
      return;
    }
    if constexpr (shape_t::may_have_accelerations) {
      if (model.has_accelerations) {
        model.accelerations(t, y.data(), u.data(), p.data(), dydt.data() + m);
        return;
      }
    }
    matrix M = new_matrix();  // symmetric: row- and column-major agree
    coordinates f = new_coordinates();
    model.mass_matrix_and_forcing(t, y.data(), u.data(), p.data(), M.data(), f.data());
    trailing<n>(dydt, m) = spd_solver<n, max_n>(M).solve(f);
  }

  // (with the controls where a finite-time move has them at t)
  double energy(double t, const vector& y) const {
    controls value{}, rate{}, acceleration{};
    controls_at(t, value, rate, acceleration);
    return model.energy(t, y.data(), value.data(), p.data());
  }

  // Whether stop k holds its contact by its reset's own law (a reset without an impact) rather
  // than by Newton's impulse along M^-1 G^T.
  bool reset_law(std::size_t k) const {
    if constexpr (shape_t::events > 0)
      return k < model.n_events && model.event_has_reset[k] && !model.event_has_impact[k];
    else
      return false;
  }

  // The change of the accelerations that stop k's force lambda makes, per unit of lambda, given
  // its gradient G and w = M^-1 G^T: Newton's w for an impact. For a reset, the direction d in
  // which the reset changes the velocities (G d = 1), scaled so that G D = G w: the limit of the
  // reset's own impacts, which hold the stop with the velocities the reset leaves alone moving
  // freely (theta1_dot -> -r theta1_dot holds theta1 and leaves theta2 its free acceleration);
  // one stop's lambda is the same for either law.
  coordinates stop_direction(std::size_t k, double t, const vector& y, const coordinates& G,
                             const coordinates& w) const {
    if (!reset_law(k)) return w;
    const std::optional<coordinates> d = reset_change(k, t, y, G, w);
    return d ? coordinates(*d * ordered_dot(G, w)) : w;
  }

  // True when M(q, t) is numerically positive definite (what the model's motion needs).
  bool mass_matrix_positive_definite(double t, const vector& y) const {
    matrix M = zero_matrix();
    controls value{}, rate{}, acceleration{};
    controls_at(t, value, rate, acceleration);
    model.mass_matrix(t, y.data(), value.data(), p.data(), M.data());
    if (!M.allFinite()) return false;
    const std::vector<double> eigenvalues = symmetric_eigenvalues(M.data(), coordinate_count());  // increasing
    const double largest = std::max(std::abs(eigenvalues.front()), std::abs(eigenvalues.back()));
    return eigenvalues.front() > 1e-12 * largest;
  }

 private:
  struct controls_now {
    controls value{}, rate{}, acceleration{};
  };

  // M and f at (t, y) with the controls c: of the moving controls during a finite-time move.
  void mass_matrix_and_forcing(double t, const vector& y, const controls_now& c, matrix& M, coordinates& f) const {
    if (shape_t::controls > 0 && move.active) {
      model.mass_matrix(t, y.data(), c.value.data(), p.data(), M.data());
      model.forcing_moving(t, y.data(), c.value.data(), p.data(), c.rate.data(), c.acceleration.data(), f.data());
    } else {
      model.mass_matrix_and_forcing(t, y.data(), c.value.data(), p.data(), M.data(), f.data());
    }
  }

  // M, f, each held stop's gradient and curvature at (ta, ya), less their values in `now`.
  struct held_changes {
    matrix M;
    coordinates f;
    std::array<coordinates, max_complementarity_size> G;
    contact_forces curvature{};
  };
  held_changes changes_ahead(double ta, const vector& ya, const held_solution& now) const {
    held_changes d;
    controls_now c;
    controls_at(ta, c.value, c.rate, c.acceleration);
    d.M = new_matrix();
    d.f = new_coordinates();
    mass_matrix_and_forcing(ta, ya, c, d.M, d.f);
    d.M -= now.M;
    d.f -= now.f;
    for (std::size_t i = 0; i < contact.count; ++i) {
      d.G[i] = zero_coordinates();
      if constexpr (shape_t::events > 0) {
        const std::size_t k = contact.events[i];
        model.guard_gradient(k, ta, ya.data(), c.value.data(), p.data(), d.G[i].data());
        d.curvature[i] =
            model.guard_curvature(k, ta, ya.data(), c.value.data(), p.data(), c.rate.data(), c.acceleration.data()) -
            now.curvature[i];
      }
      d.G[i] -= now.G[i];
    }
    return d;
  }

  // d for stop_direction: the reset's change of the velocities per unit change of the normal
  // velocity, from two approaches along w (towards the stop, sigma apart, the velocities along
  // the stop unchanged); none when the reset leaves the normal velocity as it is.
  std::optional<coordinates> reset_change(std::size_t k, double t, const vector& y, const coordinates& G,
                                          const coordinates& w) const {
    if constexpr (shape_t::events > 0) {
      const int m = coordinate_count();
      const coordinates along = w / ordered_dot(G, w);  // G along = 1
      const double v = ordered_dot(G, trailing<n>(y, m));
      const double sigma = 1e-3 * std::max(1.0, trailing<n>(y, m).cwiseAbs().maxCoeff());
      const int approach = model.event_directions[k] < 0 ? -1 : 1;  // the sign of dg/dt towards the stop
      controls value{}, rate{}, acceleration{};
      controls_at(t, value, rate, acceleration);
      auto change = [&](double speed) {
        vector before = y;
        trailing<n>(before, m) += (approach * speed - v) * along;
        vector after = before;
        model.event_reset(k, t, before.data(), value.data(), p.data(), after.data());
        return coordinates(trailing<n>(after, m) - trailing<n>(before, m));
      };
      const coordinates d = change(2 * sigma) - change(sigma);
      const double normal = ordered_dot(G, d);
      if (!d.allFinite() || !(std::abs(normal) > 1e-6 * sigma)) return std::nullopt;
      return coordinates(d / normal);
    } else {
      return std::nullopt;
    }
  }

  // contact_force of two or more held stops: A lambda = -b with A_ij = G_i D_j (D of
  // stop_direction: M^-1 G_j^T for impacts, and A symmetric) and b_i = G_i q_ddot_free +
  // curvature_i (a redundant stop carries nothing); the solve's quantities are written in `out`
  // (its M and f are not). Not inlined: kept out of the right-hand side's code, where one stop
  // held is the common case.
  [[gnu::noinline]] double held_forces(double t, const vector& y, const controls_now& u_now,
                                       const spd_solver<n, max_n>& solver, const coordinates& f, coordinates* q_ddot,
                                       contact_forces* each, held_solution& out) const {
    const std::size_t c = contact.count;
    auto &G = out.G, &w = out.w;
    contact_forces b{};
    out.symmetric = true;
    G[0] = w[0] = zero_coordinates();  // (c >= 2)
    for (std::size_t i = 0; i < c; ++i) {
      G[i] = zero_coordinates();
      model.guard_gradient(contact.events[i], t, y.data(), u_now.value.data(), p.data(), G[i].data());
      w[i] = new_coordinates();
    }
    out.free = new_coordinates();
    solver.solve(f, G[0], out.free, w[0]);
    for (std::size_t i = 1; i < c; i += 2)
      if (i + 1 < c)
        solver.solve(G[i], G[i + 1], w[i], w[i + 1]);
      else
        w[i] = solver.solve(G[i]);
    for (std::size_t i = 0; i < c; ++i) {
      w[i] = stop_direction(contact.events[i], t, y, G[i], w[i]);
      out.symmetric = out.symmetric && !reset_law(contact.events[i]);
      out.curvature[i] = model.guard_curvature(contact.events[i], t, y.data(), u_now.value.data(), p.data(),
                                               u_now.rate.data(), u_now.acceleration.data());
      b[i] = ordered_dot(G[i], out.free) + out.curvature[i];
    }
    for (std::size_t i = 0; i < c; ++i)
      for (std::size_t j = 0; j < c; ++j) out.A[i + c * j] = ordered_dot(G[i], w[j]);
    solve_held(out.A.data(), b.data(), static_cast<int>(c), out.lambda.data(), out.symmetric);
    coordinates acc = out.free;
    double sum = 0;
    for (std::size_t i = 0; i < c; ++i) {
      acc += out.lambda[i] * w[i];
      sum += out.lambda[i];
    }
    if (q_ddot) *q_ddot = acc;
    if (each) *each = out.lambda;
    return sum;
  }

  static parameters initial_parameters() {
    if constexpr (shape_t::dynamic)
      return parameters{};  // the table's defaults are set by its user
    else
      return Model::default_parameters;
  }
  static controls initial_controls() {
    if constexpr (shape_t::dynamic)
      return controls{};
    else
      return Model::default_controls;
  }
};

}  // namespace elgen::runtime
