// The runtime compiled once for models given as data (erased_model: sizes known at run time,
// functions through pointers) computes exactly what the runtime instantiated for each generated
// model computes: the same samples, events and outcome, to the bit. Models with every kind of
// event (impacts, resets, stops that hold a contact and release it, sets with closed-form and
// quadrature configurations, finite-time moves, conditions, terminal events, time-dependent
// guards), at tolerances from 1e-6 to 1e-13, from the default and from random starts, with both
// integration pairs.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bead_on_rod_runs.hpp"
#include "bouncing_ball_runs.hpp"
#include "clock_runs.hpp"
#include "damped_driven_pendulum_runs.hpp"
#include "double_pendulum_runs.hpp"
#include "double_pendulum_wall_runs.hpp"
#include "elgen/runtime/erased_model.hpp"
#include "elgen/runtime/simulation.hpp"
#include "furze_pivot_impact_runs.hpp"
#include "furze_pivot_runs.hpp"
#include "mover_runs.hpp"
#include "orthogonal_pendulum_runs.hpp"
#include "planar_chain_runs.hpp"
#include "reverser_runs.hpp"
#include "seated_swing_move_runs.hpp"
#include "seated_swing_runs.hpp"
#include "sideways_push_runs.hpp"
#include "simple_pendulum_runs.hpp"
#include "slider_quadrature_runs.hpp"
#include "spherical_pendulum_runs.hpp"
#include "standing_swing_runs.hpp"
#include "table_ball_runs.hpp"

namespace {

using namespace elgen::runtime;

// Everything a run delivers, as numbers: each sample (t, state, controls, contact force), each
// event (index, time, label length, energies, states and controls after and before), and the
// outcome with the integrator's statistics.
template <class Model, template <class> class Stages>
std::vector<double> trace(const lagrangian_system<Model>& system, const typename lagrangian_system<Model>::vector& y0,
                          const run_options& options) {
  const std::size_t n_state = system.model.n_state, n_controls = system.model.n_controls;
  std::vector<double> out;
  const sample_function<Model> sink = [&](double t, const typename lagrangian_system<Model>::vector& y,
                                          const typename lagrangian_system<Model>::controls& u, double force) {
    out.push_back(t);
    for (std::size_t i = 0; i < n_state; ++i) out.push_back(y[static_cast<Eigen::Index>(i)]);
    for (std::size_t c = 0; c < n_controls; ++c) out.push_back(u[c]);
    out.push_back(force);
  };
  const event_function<Model> log = [&](const event_record<Model>& e) {
    out.insert(out.end(),
               {static_cast<double>(e.index), e.time, static_cast<double>(e.event), static_cast<double>(e.label.size()),
                e.energy_before, e.energy_after, static_cast<double>(e.zeno_impacts), e.zeno_remainder});
    for (std::size_t i = 0; i < n_state; ++i) out.push_back(e.y_after[static_cast<Eigen::Index>(i)]);
    for (std::size_t i = 0; i < n_state; ++i) out.push_back(e.y_before[static_cast<Eigen::Index>(i)]);
    for (std::size_t c = 0; c < n_controls; ++c) out.push_back(e.u_after[c]);
  };
  const run_result r = simulate_pair<Model, Stages>(system, y0, options, sink, log, nullptr);
  out.insert(out.end(), {static_cast<double>(r.status), r.t_stop, static_cast<double>(r.events),
                         static_cast<double>(r.stats.accepted), static_cast<double>(r.stats.rejected),
                         static_cast<double>(r.stats.evaluations), r.zeno_remainder});
  return out;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// The first index where two traces differ (for the failure message).
std::size_t first_difference(const std::vector<double>& a, const std::vector<double>& b) {
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && std::memcmp(&a[i], &b[i], sizeof(double)) == 0) ++i;
  return i;
}

template <class Model, template <class> class Stages>
void expect_same_runs(const char* pair, double t_end) {
  const erased_model table = erase_model<Model>();
  ASSERT_TRUE(fits_erased_runtime(table)) << Model::name;
  std::mt19937 random(12345);
  std::uniform_real_distribution<double> offset(-0.05, 0.05);
  std::size_t checked = 0;
  for (int start = 0; start < 3; ++start) {
    lagrangian_system<Model> built;
    lagrangian_system<erased_model> erased;
    erased.model = table;
    for (std::size_t i = 0; i < Model::n_parameters; ++i) erased.p[i] = built.p[i];
    for (std::size_t c = 0; c < Model::n_controls; ++c) erased.u[c] = built.u[c];
    typename lagrangian_system<Model>::vector y0;
    typename lagrangian_system<erased_model>::vector z0 = erased.zero_state();
    ASSERT_EQ(z0.size(), static_cast<Eigen::Index>(Model::n_state));
    for (std::size_t i = 0; i < Model::n_state; ++i) {
      const double v = Model::default_state[i] + (start == 0 ? 0.0 : offset(random));
      y0[static_cast<Eigen::Index>(i)] = v;
      z0[static_cast<Eigen::Index>(i)] = v;
    }
    for (double tol : {1e-6, 1e-9, 1e-13}) {
      run_options o;
      o.t_end = t_end;
      o.sample_dt = 0.05;
      o.integrator.rtol = o.integrator.atol = tol;
      const std::vector<double> a = trace<Model, Stages>(built, y0, o);
      const std::vector<double> b = trace<erased_model, Stages>(erased, z0, o);
      EXPECT_GT(a.size(), 20u);
      EXPECT_TRUE(same_bits(a, b)) << Model::name << " " << pair << " start " << start << " tol " << tol << ": sizes "
                                   << a.size() << ", " << b.size() << "; first difference at "
                                   << first_difference(a, b);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 9u);
}

template <class Model>
void expect_same(double t_end = 6) {
  expect_same_runs<Model, dop853_stages>("dop853", t_end);
  expect_same_runs<Model, dopri5_stages>("dopri5", t_end);
}

}  // namespace

TEST(erased_runtime, smooth_models_give_the_built_in_bits) {
  expect_same<elgen::models::simple_pendulum>();
  expect_same<elgen::models::double_pendulum>();
  expect_same<elgen::models::orthogonal_pendulum>();
  expect_same<elgen::models::spherical_pendulum>();
  expect_same<elgen::models::damped_driven_pendulum>();  // explicit t
  expect_same<elgen::models::planar_chain>();            // no closed-form accelerations: M q'' = f
}

TEST(erased_runtime, impacts_resets_and_contact_give_the_built_in_bits) {
  expect_same<elgen::models::bouncing_ball>(10);  // impacts accumulate: Zeno, contact, release
  expect_same<elgen::models::furze_pivot>();
  expect_same<elgen::models::furze_pivot_impact>();
  expect_same<elgen::models::double_pendulum_wall>();
  expect_same<elgen::models::table_ball>();  // a moving stop (explicit t)
  expect_same<elgen::models::bead_on_rod>();
}

TEST(erased_runtime, sets_moves_conditions_and_terminal_events_give_the_built_in_bits) {
  expect_same<elgen::models::seated_swing>();
  expect_same<elgen::models::standing_swing>();
  expect_same<elgen::models::seated_swing_move>();  // a finite-time move
  expect_same<elgen::models::slider_quadrature>();  // configuration after a set by quadrature
  expect_same<elgen::models::mover>();
  expect_same<elgen::models::sideways_push>();
  expect_same<elgen::models::reverser>();
  expect_same<elgen::models::clock>();
}

// What the runtime compiled for erased_model cannot hold is refused, never truncated.
TEST(erased_runtime, only_models_within_the_capacities_fit) {
  erased_model m = erase_model<elgen::models::double_pendulum>();
  EXPECT_TRUE(fits_erased_runtime(m));
  m.n_coordinates = static_cast<std::size_t>(erased_max_coordinates) + 1;
  m.n_state = 2 * m.n_coordinates;
  EXPECT_FALSE(fits_erased_runtime(m));
  m = erase_model<elgen::models::double_pendulum>();
  m.n_events = erased_max_events + 1;
  EXPECT_FALSE(fits_erased_runtime(m));
  m = erase_model<elgen::models::double_pendulum>();
  m.n_controls = erased_max_controls + 1;
  EXPECT_FALSE(fits_erased_runtime(m));
  m = erase_model<elgen::models::double_pendulum>();
  m.n_parameters = erased_max_parameters + 1;
  EXPECT_FALSE(fits_erased_runtime(m));
  m = erase_model<elgen::models::double_pendulum>();
  m.n_state = 3;  // not (q, q_dot)
  EXPECT_FALSE(fits_erased_runtime(m));
}
