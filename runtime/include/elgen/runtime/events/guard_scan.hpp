#pragma once
// Scanning one step of the dense output for guard crossings, touches and contact releases.
// Model independent: the guards come from a sampling function
//   void sample(double t, guard_values<K>& v)
// that fills g_k(t), their rates dg_k/dt and bounds on their rounding errors (|g_k| <= bound_k
// is "at zero"), and, while contacts hold, each held stop's contact force towards its allowed
// side and that force's rate (a release is where a force stops pushing: it is scanned like a
// guard, its pieces halved where its shape is not resolved, its sign change located).
//
// The step (a, b] is cut into `pieces` pieces. A piece whose sampled values and rates do not
// explain the guard's shape (its cubic Hermite model changes sign more often than the end
// values do, dips towards zero, or the rates disagree with the change of g across the piece) is
// halved, up to `max_depth` times, so that a guard oscillating fast inside one step has each of
// its crossings seen. In a piece that is resolved:
//   - g leaves its side s by the end: a crossing, located on g (from the turn of g when the
//     piece starts at zero, as after an event);
//   - g starts at zero and ends clearly (beyond its bound) on the far side without any visible
//     excursion onto side s: a crossing at the start (a rebound too small to be resolved);
//   - g stays on side s but turns towards zero and back inside: its extremum is located; on the
//     far side it is a crossing, within the bound of zero a touch (grazing).
// The earliest hit of all guards wins.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
#include <utility>

#include "elgen/runtime/events/event_location.hpp"

namespace elgen::runtime {

template <std::size_t K>
constexpr std::array<double, K> unknown_values() {
  std::array<double, K> a{};
  for (auto& x : a) x = std::numeric_limits<double>::quiet_NaN();
  return a;
}

template <std::size_t K>
struct guard_values {
  std::array<double, K> g{}, rate{}, bound{};
  // d2g/dt2 along the motion where it is known (a stop's guard of q and t), else NaN: with it the
  // shape test also checks the rate, so a guard moving fast by its own time dependence (a
  // vibrating table) inside a long step of a smooth motion is halved until it is resolved.
  std::array<double, K> acceleration = unknown_values<K>();
  // Of a held stop: its contact force towards its allowed side (> 0: the contact holds) and that
  // force's rate; zero for every other guard.
  std::array<double, K> push{}, push_rate{};
};

enum class hit_kind { crossing, grazing, release };

struct scan_hit {
  double time = 0;
  std::size_t k = 0;  // the guard (of a release: the stop released)
  hit_kind kind = hit_kind::crossing;
  // Of a crossing: the guards k < 64 (bit k) found crossing in the same piece within a few ulps
  // of `time` (simultaneous with it: two guards equal along the motion cross together).
  std::uint64_t together = 0;
};

struct scan_options {
  int pieces = 4;
  int max_depth = 12;          // a piece is halved at most this often (4096 leaves per piece)
  bool watch_release = false;  // contacts hold: look for each held stop's push changing sign
  // Guards k < 64 with bit k set: no touch is looked for in the first piece of the scan, and no
  // crossing while the value stays within its rounding band (the body has just been released
  // from them: its rate towards the guard is a rounding residue of either sign).
  std::uint64_t no_touch_in_first_piece = 0;
  bool just_released(std::size_t k) const { return k < 64 && ((no_touch_in_first_piece >> k) & 1u) != 0; }
};

// The side of a guard: its sign where it is clearly nonzero, else its rate's (after an event
// the guard is at zero and its rate says where the motion goes).
inline int guard_side(double g, double rate, double bound, double t) {
  const double tiny =
      std::max(bound, 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t)) * std::abs(rate));
  if (std::abs(g) > tiny || rate == 0.0) return sign_of(g);
  return sign_of(rate);
}

// Whether a sampler also gives one guard's value alone: double guard(double t, std::size_t k).
template <class Sample, class = void>
struct has_guard_only : std::false_type {};
template <class Sample>
struct has_guard_only<Sample, std::void_t<decltype(std::declval<Sample&>().guard(0.0, std::size_t{0}))>>
    : std::true_type {};

// K: the arrays' length; the first `count` guards are scanned (all K unless fewer are in use).
template <std::size_t K, class Sample>
class guard_scanner {
 public:
  guard_scanner(Sample& sample, const std::array<int, K>& side, const scan_options& options, std::size_t count = K)
      : sample_(sample), side_(side), o_(options), count_(count < K ? count : K) {}

  // The earliest hit in (a, b], given the values at a. When there is none, at_b holds the values
  // at b.
  std::optional<scan_hit> scan(double a, const guard_values<K>& at_a, double b, guard_values<K>& at_b) {
    guard_values<K> v0 = at_a;
    double t0 = a;
    for (int p = 1; p <= o_.pieces; ++p) {
      const double t1 = p == o_.pieces ? b : a + (b - a) * p / o_.pieces;
      if (!(t1 > t0)) continue;
      guard_values<K> v1;
      sample_(t1, v1);
      if (auto hit = piece(t0, v0, t1, v1, 0, p == 1)) return hit;
      v0 = v1;
      t0 = t1;
    }
    at_b = v0;
    return std::nullopt;
  }

  // Whether the rate's samples at the ends of a piece (d: s*rate*h) leave it unresolved given the
  // accelerations c (s*d2g/dt2*h^2): the trapezoid rule's defect on the rate, |d1 - d0 - (c0 +
  // c1)/2|, above half the distance of the nearer end from zero.
  static bool unresolved_rate(double p0, double p1, double d0, double d1, double c0, double c1, double bound) {
    if (!std::isfinite(c0) || !std::isfinite(c1)) return false;
    const bool zero0 = std::abs(p0) <= bound, zero1 = std::abs(p1) <= bound;
    if (zero0 && zero1) return false;
    const double nearest = zero0 ? std::abs(p1) : zero1 ? std::abs(p0) : std::min(std::abs(p0), std::abs(p1));
    return std::abs((d1 - d0) - 0.5 * (c0 + c1)) > 0.5 * nearest;
  }

  // Whether the guard's Taylor parabola at the start of a piece (p0 + d0 x + c0 x^2 / 2, x in
  // units of the piece) returns to zero early in it, where the end values cannot show how often:
  // from zero (or a rounding residue beyond it, after an event), moving away and accelerating
  // back, a return in the piece's first half (a longer piece may hold several returns and
  // departures, as a table moving fast under a ball); from side s, a zero of the parabola inside
  // a piece that ends clearly on side s (a dip below zero and back).
  static bool hidden_return(double p0, double p1, double d0, double c0, double bound) {
    if (!std::isfinite(c0)) return false;
    if (p0 <= bound) {
      if (!(d0 > 0 && c0 < 0)) return false;
      const double x = (-d0 - std::sqrt(std::max(0.0, d0 * d0 - 2 * c0 * p0))) / c0;
      return x < (p1 > bound ? 1.0 : 0.5);
    }
    if (!(p1 > bound)) return false;
    double x = std::numeric_limits<double>::infinity();  // the first root in (0, inf)
    if (c0 == 0) {
      if (d0 < 0) x = -p0 / d0;
    } else {
      const double disc = d0 * d0 - 2 * c0 * p0;
      if (disc >= 0) {
        const double r = std::sqrt(disc);
        for (double root : {(-d0 - r) / c0, (-d0 + r) / c0})
          if (root > 0) x = std::min(x, root);
      }
    }
    return x < 1;
  }

  // Whether the samples at the ends of a piece leave the guard's shape on it unresolved. p: s*g
  // at the ends, d: s*rate*h (h the piece's length); an end within `bound` of zero is at zero.
  // Unresolved: the rates do not explain the change across the piece (|p1 - p0 - (d0 + d1)/2|,
  // the trapezoid rule's defect, above half the distance of the nearer end from zero); the cubic
  // Hermite model changes sign more often than the ends do (an end at zero takes its rate's
  // sign); or, both ends clearly on side s, the model dips below half the nearer end's distance.
  static bool unresolved_shape(double p0, double p1, double d0, double d1, double bound) {
    const bool zero0 = std::abs(p0) <= bound, zero1 = std::abs(p1) <= bound;
    if (zero0 && zero1) return false;
    const double nearest = zero0 ? std::abs(p1) : zero1 ? std::abs(p0) : std::min(std::abs(p0), std::abs(p1));
    if (std::abs((p1 - p0) - 0.5 * (d0 + d1)) > 0.5 * nearest) return true;
    // The common case, both ends on side s: the Hermite model stays within (4/27)(|d0| + |d1|)
    // of the chord, which lies between p0 and p1, so it neither changes sign nor dips.
    if (!zero0 && !zero1 && p0 > 0 && p1 > 0 && (4.0 / 27) * (std::abs(d0) + std::abs(d1)) < 0.5 * nearest)
      return false;
    const int first = zero0 ? sign_of(d0) : sign_of(p0), last = zero1 ? 0 : sign_of(p1);
    int changes = 0, prev = first;
    double lowest = std::min(p0, p1);
    for (int i = 1; i <= 8; ++i) {
      int sg = last;
      if (i < 8) {
        const double x = i / 8.0, x2 = x * x, x3 = x2 * x;
        const double h = (2 * x3 - 3 * x2 + 1) * p0 + (x3 - 2 * x2 + x) * d0 + (-2 * x3 + 3 * x2) * p1 + (x3 - x2) * d1;
        sg = std::abs(h) <= bound ? 0 : sign_of(h);
        lowest = std::min(lowest, h);
      }
      if (sg != 0 && prev != 0 && sg != prev) ++changes;
      if (sg != 0) prev = sg;
    }
    const int expected = first != 0 && last != 0 && first != last ? 1 : 0;
    if (changes > expected) return true;
    return !zero0 && !zero1 && p0 > 0 && p1 > 0 && lowest < 0.5 * nearest;
  }

 private:
  std::optional<scan_hit> piece(double t0, const guard_values<K>& v0, double t1, const guard_values<K>& v1, int depth,
                                bool first) {
    if (depth < o_.max_depth && needs_refinement(t0, v0, t1, v1)) {
      const double tm = 0.5 * (t0 + t1);
      if (tm > t0 && tm < t1) {
        guard_values<K> vm;
        sample_(tm, vm);
        if (auto hit = piece(t0, v0, tm, vm, depth + 1, first)) return hit;
        return piece(tm, vm, t1, v1, depth + 1, false);
      }
    }
    std::optional<scan_hit> best;
    auto consider = [&](std::optional<scan_hit> h) {
      if (h && (!best || h->time < best->time)) best = h;
    };
    std::array<double, K> crossing_at;  // each guard's crossing in the piece (+inf: none)
    for (std::size_t k = 0; k < count_; ++k) {
      const std::optional<scan_hit> h = leaf(k, t0, v0, t1, v1, first);
      crossing_at[k] = h && h->kind == hit_kind::crossing ? h->time : std::numeric_limits<double>::infinity();
      consider(h);
    }
    if (best && best->kind == hit_kind::crossing) {
      const double window = 8 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(best->time));
      for (std::size_t k = 0; k < count_ && k < 64; ++k)
        if (crossing_at[k] <= best->time + window) best->together |= std::uint64_t{1} << k;
    }
    if (o_.watch_release)
      for (std::size_t k = 0; k < count_; ++k)
        if (v0.push[k] > 0 && !(v1.push[k] > 0))
          consider(scan_hit{locate_sign_change([&](double t) { return value(t).push[k]; }, t0, t1, 1), k,
                            hit_kind::release});
    return best;
  }

  bool needs_refinement(double t0, const guard_values<K>& v0, double t1, const guard_values<K>& v1) const {
    const double h = t1 - t0;
    for (std::size_t k = 0; k < count_; ++k) {
      const int s = side_[k];
      if (s == 0) continue;
      const double bound = std::max(v0.bound[k], v1.bound[k]);
      if (unresolved_shape(s * v0.g[k], s * v1.g[k], s * v0.rate[k] * h, s * v1.rate[k] * h, bound)) return true;
      if (!std::isfinite(v0.acceleration[k])) continue;  // a guard that does not move by itself
      if (unresolved_rate(s * v0.g[k], s * v1.g[k], s * v0.rate[k] * h, s * v1.rate[k] * h,
                          s * v0.acceleration[k] * h * h, s * v1.acceleration[k] * h * h, bound))
        return true;
      if (hidden_return(s * v0.g[k], s * v1.g[k], s * v0.rate[k] * h, s * v0.acceleration[k] * h * h, bound))
        return true;
    }
    if (o_.watch_release)  // a held stop's force is scanned like a guard: a dip inside is halved
      for (std::size_t k = 0; k < count_; ++k)
        if (v0.push[k] > 0 && v1.push[k] > 0 &&
            unresolved_shape(v0.push[k], v1.push[k], v0.push_rate[k] * h, v1.push_rate[k] * h, 0))
          return true;
    return false;
  }

  std::optional<scan_hit> leaf(std::size_t k, double t0, const guard_values<K>& v0, double t1,
                               const guard_values<K>& v1, bool first) {
    const int s = side_[k];
    if (s == 0) return std::nullopt;
    if (!(s * v1.g[k] > 0)) return ends_beyond(k, t0, v0, t1, v1, first);
    const double p0 = s * v0.g[k], p1 = s * v1.g[k], q0 = s * v0.rate[k], q1 = s * v1.rate[k];
    if (p0 > 0 && q0 < 0 && q1 > 0 && !(first && o_.just_released(k)) && may_reach_zero(p0, p1, q0, q1, t1 - t0))
      return turns_inside(k, t0, v0, t1, v1);
    return std::nullopt;
  }

  // Whether a guard clearly on its side at both ends of a resolved piece (p = s g, q = s rate,
  // over a piece of length h) can come near zero inside it: the cubic Hermite model stays within
  // (4/27)(|q0| + |q1|) h of the chord (a turn that stays far from zero, or the rounding noise
  // of a rate that is zero, as of a stop's guard while another holds the body, needs no search).
  static bool may_reach_zero(double p0, double p1, double q0, double q1, double h) {
    return !((4.0 / 27) * (std::abs(q0) + std::abs(q1)) * h < 0.5 * std::min(p0, p1));
  }

  // Guard k ends the piece at zero or beyond it (on the far side of its side s).
  std::optional<scan_hit> ends_beyond(std::size_t k, double t0, const guard_values<K>& v0, double t1,
                                      const guard_values<K>& v1, bool first) {
    const int s = side_[k];
    const double p0 = s * v0.g[k], p1 = s * v1.g[k];
    const double q0 = s * v0.rate[k], q1 = s * v1.rate[k];
    auto g = [&](double t) { return guard_at(t, k); };
    // Just released from this stop, at zero rate towards it: a value still within the band of
    // zero is a rounding residue of the separation, not a crossing (a true penetration leaves
    // the band, and is a crossing below).
    if (first && o_.just_released(k) && p1 >= -v1.bound[k]) return std::nullopt;
    if (p0 > 0) return scan_hit{locate_sign_change(g, t0, t1, s), k, hit_kind::crossing};
    // The piece starts at zero (after an event): the crossing follows an excursion onto side s.
    if (q0 > 0 && q1 < 0) {
      auto rate = [&](double t) { return value(t).rate[k]; };
      const double tm = locate_sign_change(rate, t0, t1, s);
      if (s * g(tm) > 0) return scan_hit{locate_sign_change(g, tm, t1, s), k, hit_kind::crossing};
    }
    if (!(p1 < -v1.bound[k])) return std::nullopt;
    // Clearly on the far side with no excursion seen: where it left the band of zero.
    if (!(p0 + v0.bound[k] > 0)) return scan_hit{t0, k, hit_kind::crossing};
    auto beyond = [&](double t) {
      const guard_values<K>& v = value(t);
      return s * v.g[k] + v.bound[k];
    };
    return scan_hit{locate_sign_change(beyond, t0, t1, 1), k, hit_kind::crossing};
  }

  // Guard k goes towards zero and away again inside the piece: at its extremum it crossed
  // (beyond rounding), grazed (within it) or stayed on its side.
  std::optional<scan_hit> turns_inside(std::size_t k, double t0, const guard_values<K>& v0, double t1,
                                       const guard_values<K>& v1) {
    const int s = side_[k];
    auto g = [&](double t) { return guard_at(t, k); };
    auto rate = [&](double t) { return value(t).rate[k]; };
    const double tm = locate_sign_change(rate, t0, t1, -s);
    const guard_values<K> vm = value(tm);
    const double gm = s * vm.g[k];
    const double tiny = std::max(vm.bound[k], 1e3 * std::numeric_limits<double>::epsilon() *
                                                  std::max({1.0, std::abs(v0.g[k]), std::abs(v1.g[k])}));
    if (gm < 0 && std::abs(gm) > tiny) return scan_hit{locate_sign_change(g, t0, tm, s), k, hit_kind::crossing};
    if (std::abs(gm) <= tiny) return scan_hit{tm, k, hit_kind::grazing};
    return std::nullopt;
  }

  const guard_values<K>& value(double t) {
    sample_(t, scratch_);
    return scratch_;
  }

  // Guard k alone at t, where the sampler can give it without the rest (locating a crossing
  // reads nothing else): the same value as value(t).g[k].
  double guard_at(double t, std::size_t k) {
    if constexpr (has_guard_only<Sample>::value)
      return sample_.guard(t, k);
    else
      return value(t).g[k];
  }

  Sample& sample_;
  const std::array<int, K>& side_;
  scan_options o_;
  std::size_t count_;
  guard_values<K> scratch_;
};

}  // namespace elgen::runtime
