// The Zeno watcher alone: geometric sequences of firings, their accumulation time, sequences
// that are not geometric, and when a rebound is too small to resolve.
#include "elgen/runtime/events/zeno_watch.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace elgen::runtime;

TEST(zeno_watch, a_geometric_sequence_gives_its_accumulation_time) {
  // Flights f0 rho^i from t = 1: t_inf = 1 + f0 / (1 - rho).
  const double f0 = 0.5, rho = 0.6, v0 = 3.0;
  zeno_watcher w;
  double t = 1.0, flight = f0, v = v0;
  std::optional<zeno_estimate> z;
  for (int i = 0; i < 6; ++i) {
    z = w.record(t, v);
    if (i < 5) {
      EXPECT_FALSE(z) << "needs six firings";
    }
    t += flight;
    flight *= rho;
    v *= rho;
  }
  ASSERT_TRUE(z);
  const double t_last = t - flight / rho;
  EXPECT_NEAR(t_last + z->remainder, 1.0 + f0 / (1 - rho), 1e-14);
  EXPECT_NEAR(z->ratio, rho, 1e-14);
  EXPECT_LT(z->error, 1e-12);
}

TEST(zeno_watch, shrinking_then_growing_or_inconsistent_ratios_are_not_geometric) {
  zeno_watcher grow;
  const double times[] = {0, 1, 1.5, 1.75, 1.9, 2.2};
  for (double t : times) EXPECT_FALSE(grow.record(t, 1.0 / (1 + t)));
  zeno_watcher spread;  // ratios 0.5, 0.8, 0.5, 0.8
  double t = 0, flight = 1;
  for (int i = 0; i < 6; ++i) {
    EXPECT_FALSE(spread.record(t, 1.0 / (1 + i)));
    t += flight;
    flight *= i % 2 ? 0.5 : 0.8;
  }
  zeno_watcher speeds;  // flights shrink but the rebounds do not
  t = 0, flight = 1;
  for (int i = 0; i < 6; ++i) {
    EXPECT_FALSE(speeds.record(t, 1.0));
    t += flight;
    flight *= 0.5;
  }
}

TEST(zeno_watch, a_rebound_below_the_guards_rounding_or_the_ulp_of_t_is_unresolvable) {
  const double a = 9.8;
  EXPECT_TRUE(rebound_resolvable(1.0, a, 1e-15, 1.0));
  // Apex v^2 / 2a against 1e4 rounding bounds.
  const double bound = 1e-15, v_edge = std::sqrt(2 * a * 1e4 * bound);
  EXPECT_TRUE(rebound_resolvable(1.01 * v_edge, a, bound, 1.0));
  EXPECT_FALSE(rebound_resolvable(0.99 * v_edge, a, bound, 1.0));
  // The flight 2 v / a against 1e5 ulps of t, with a guard of no rounding (g = z near z = 0).
  const double v_flight = 1e5 * std::numeric_limits<double>::epsilon() * 1e3 * a / 2;
  EXPECT_TRUE(rebound_resolvable(1.01 * v_flight, a, 0.0, 1e3));
  EXPECT_FALSE(rebound_resolvable(0.99 * v_flight, a, 0.0, 1e3));
  // A plastic impact (no rebound) under a force towards the stop; a body that never returns.
  EXPECT_FALSE(rebound_resolvable(0.0, a, bound, 1.0));
  EXPECT_TRUE(rebound_resolvable(1e-30, -a, bound, 1.0));
}

TEST(zeno_watch, a_single_rebound_remainder_is_the_sum_of_its_flights) {
  const zeno_estimate z = zeno_watcher::single_rebound(2.0, 4.0, 0.5);
  EXPECT_DOUBLE_EQ(z.remainder, 2 * 2.0 / 4.0 / (1 - 0.5));
  EXPECT_DOUBLE_EQ(zeno_watcher::single_rebound(0.0, 4.0, 0.0).remainder, 0.0);
}
