// The guard scanner alone, on guards given as functions of t: every crossing of a guard that
// changes sign many times inside one step, touches, starts at zero, and the shape test that
// decides where a piece is halved. The locator: a root to a few ulps.
#include "elgen/runtime/events/guard_scan.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "elgen/runtime/events/event_location.hpp"

using namespace elgen::runtime;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

// All hits of one guard g(t) (rate r(t)) over (a, b], scanning on from each hit as the driver
// does when nothing changes.
template <class G, class R>
std::vector<scan_hit> all_hits(G g, R r, double a, double b, double bound = 0) {
  auto sample = [&](double t, guard_values<1>& v) {
    v.g[0] = g(t);
    v.rate[0] = r(t);
    v.bound[0] = bound;
  };
  std::array<int, 1> side{};
  guard_values<1> va, vb;
  sample(a, va);
  side[0] = guard_side(va.g[0], va.rate[0], va.bound[0], a);
  std::vector<scan_hit> hits;
  scan_options o;
  o.max_depth = 12;
  for (int guard = 0; guard < 1000; ++guard) {
    guard_scanner<1, decltype(sample)> scanner(sample, side, o);
    const auto hit = scanner.scan(a, va, b, vb);
    if (!hit) break;
    hits.push_back(*hit);
    a = hit->time;
    sample(a, va);
    if (hit->kind == hit_kind::crossing) side[0] = guard_side(va.g[0], va.rate[0], va.bound[0], a);
    if (!(a < b)) break;
  }
  return hits;
}

}  // namespace

TEST(locate_sign_change, finds_a_root_to_a_few_ulps) {
  const double root = std::sqrt(2.0);
  const double t = locate_sign_change([&](double x) { return x * x - 2; }, 0.0, 3.0, -1);
  EXPECT_LE(std::abs(t - root), 4 * eps * root);
  // A badly scaled function still converges (the bisection every third step).
  const double u = locate_sign_change([&](double x) { return std::pow(x - 1.0, 9); }, 0.0, 5.0, -1);
  EXPECT_NEAR(u, 1.0, 1e-2);
}

TEST(guard_scan, every_crossing_of_a_guard_oscillating_inside_one_step) {
  // sin(w t) - c over one step of length 2: 2 * 2 * 12.7 crossings; four pieces of 0.5 each
  // hold about three periods.
  for (double w : {5.0, 40.0, 160.0}) {
    const double c = 0.5;
    const auto hits = all_hits([&](double t) { return std::sin(w * t) - c; },
                               [&](double t) { return w * std::cos(w * t); }, 0.0, 2.0);
    std::vector<double> want;
    for (int k = 0; k < 1000; ++k) {
      for (double phase : {std::asin(c), M_PI - std::asin(c)}) {
        const double t = (phase + 2 * M_PI * k) / w;
        if (t > 0 && t <= 2.0) want.push_back(t);
      }
    }
    std::sort(want.begin(), want.end());
    ASSERT_EQ(hits.size(), want.size()) << "w = " << w;
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(hits[i].kind, hit_kind::crossing);
      EXPECT_NEAR(hits[i].time, want[i], 1e-13) << "w = " << w << ", crossing " << i;
    }
  }
}

TEST(guard_scan, a_dip_across_zero_between_samples_is_two_crossings_and_a_touch_is_grazing) {
  // (t - 0.3)(t - 0.301): both roots inside the first piece, same sign at its ends.
  const auto two =
      all_hits([](double t) { return (t - 0.3) * (t - 0.301); }, [](double t) { return 2 * t - 0.601; }, 0.0, 1.0);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_NEAR(two[0].time, 0.3, 4 * eps);
  EXPECT_NEAR(two[1].time, 0.301, 4 * eps);
  const auto touch =
      all_hits([](double t) { return (t - 0.4) * (t - 0.4); }, [](double t) { return 2 * (t - 0.4); }, 0.0, 1.0);
  ASSERT_EQ(touch.size(), 1u);
  EXPECT_EQ(touch[0].kind, hit_kind::grazing);
  EXPECT_NEAR(touch[0].time, 0.4, 1e-8);
  // A near miss that stays clear of zero by more than its bound is nothing.
  EXPECT_TRUE(
      all_hits([](double t) { return (t - 0.4) * (t - 0.4) + 1e-6; }, [](double t) { return 2 * (t - 0.4); }, 0.0, 1.0)
          .empty());
}

TEST(guard_scan, a_guard_at_zero_that_drops_beyond_its_bound_is_a_crossing_never_a_silent_passage) {
  // After an event a guard sits at zero with its side from a rate of rounding size; it then goes
  // clearly to the far side without ever being visibly on its side: a crossing (a rebound too
  // small to resolve), reported where it left the band of its bound.
  auto sample = [](double t, guard_values<1>& v) {
    v.g[0] = -1e-3 * t * t - 1e-18;
    v.rate[0] = -2e-3 * t + 1e-17;
    v.bound[0] = 1e-15;
  };
  std::array<int, 1> side{1};
  guard_values<1> va, vb;
  sample(0.0, va);
  guard_scanner<1, decltype(sample)> scanner(sample, side, scan_options{});
  const auto hit = scanner.scan(0.0, va, 1.0, vb);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->kind, hit_kind::crossing);
  EXPECT_NEAR(hit->time, std::sqrt((1e-15 - 1e-18) / 1e-3), 1e-15);  // where -1e-3 t^2 - 1e-18 = -1e-15
  // Staying within the band is no crossing.
  auto small = [](double t, guard_values<1>& v) {
    v.g[0] = -1e-16 * t;
    v.rate[0] = -1e-16;
    v.bound[0] = 1e-15;
  };
  guard_scanner<1, decltype(small)> quiet(small, side, scan_options{});
  small(0.0, va);
  EXPECT_FALSE(quiet.scan(0.0, va, 1.0, vb));
}

TEST(guard_scan, the_shape_test_halves_only_unresolved_pieces) {
  // A straight approach is resolved; rates that disagree with the change across the piece, a
  // Hermite dip towards zero and extra sign changes are not.
  EXPECT_FALSE((guard_scanner<1, void (*)(double, guard_values<1>&)>::unresolved_shape(1.0, 0.5, -0.5, -0.5, 0)));
  EXPECT_TRUE((guard_scanner<1, void (*)(double, guard_values<1>&)>::unresolved_shape(0.1, 0.1, 2.0, 2.0, 0)));
  EXPECT_TRUE((guard_scanner<1, void (*)(double, guard_values<1>&)>::unresolved_shape(0.1, 0.1, -1.0, 1.0, 0)));
  EXPECT_FALSE((guard_scanner<1, void (*)(double, guard_values<1>&)>::unresolved_shape(1.0, 1.0, -0.1, 0.1, 0)));
}

TEST(guard_scan, a_release_is_where_the_contact_force_stops_pushing) {
  auto sample = [](double t, guard_values<1>& v) {
    v.g[0] = 0;
    v.rate[0] = 0;
    v.bound[0] = 1e-15;
    v.push[0] = 0.7 - t;
    v.push_rate[0] = -1;
  };
  std::array<int, 1> side{0};  // held at zero
  scan_options o;
  o.watch_release = true;
  guard_values<1> va, vb;
  sample(0.0, va);
  guard_scanner<1, decltype(sample)> scanner(sample, side, o);
  const auto hit = scanner.scan(0.0, va, 1.0, vb);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->kind, hit_kind::release);
  EXPECT_EQ(hit->k, 0u);
  EXPECT_NEAR(hit->time, 0.7, 4 * eps);
}
