#pragma once
// Watching a stop for accumulating impacts (a Zeno point), model independent.
//
// A stop's consecutive firings (times t_i, rebound speeds v_i of the relative normal velocity)
// accumulate when the last six shrink geometrically: flight ratios t_{i+1}-t_i over t_i-t_{i-1}
// and speed ratios below 1 and consistent (the flight ratios spread by at most 5%). The
// accumulation time is then t_last + the sum of the remaining flights, flight * rho / (1 - rho).
// The sequence is taken as accumulated when that remainder is below the time the tolerance can
// resolve, or when the next rebound is below what double precision can resolve at all
// (rebound_resolvable): waiting for a tail below 100 rtol would, at tight tolerances, let the
// rebounds shrink into the rounding of the guard, where crossings are no longer seen.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>

namespace elgen::runtime {

struct zeno_estimate {
  double remainder = 0;  // t_inf − t_last
  double error = 0;      // a bound on the error of the remainder (from the spread of the ratios)
  double ratio = 0;      // the flight ratio
};

class zeno_watcher {
 public:
  static constexpr std::size_t window = 6;

  void clear() { count_ = 0; }
  std::size_t size() const { return count_; }

  // Records a firing at t with rebound speed |v|; the estimate once the last six firings shrink
  // geometrically.
  std::optional<zeno_estimate> record(double t, double speed) {
    if (count_ == window) {
      std::copy(firings_.begin() + 1, firings_.end(), firings_.begin());
      --count_;
    }
    firings_[count_++] = {t, speed};
    if (count_ < window) return std::nullopt;
    bool geometric = true;
    double rho_last = 0, rho_spread = 0;
    for (std::size_t i = 2; i < window; ++i) {
      const double d0 = firings_[i - 1].t - firings_[i - 2].t, d1 = firings_[i].t - firings_[i - 1].t;
      const double rho = d1 / d0, sigma = firings_[i].speed / firings_[i - 1].speed;
      geometric = geometric && d0 > 0 && rho > 0 && rho < 0.999 && sigma >= 0 && sigma < 0.999;
      if (i > 2) rho_spread = std::max(rho_spread, std::abs(rho - rho_last));
      rho_last = rho;
    }
    if (!(geometric && rho_spread <= 0.05 * rho_last)) return std::nullopt;
    const double last_flight = firings_[window - 1].t - firings_[window - 2].t;
    zeno_estimate z;
    z.ratio = rho_last;
    z.remainder = last_flight * rho_last / (1 - rho_last);
    z.error = z.remainder * rho_spread / (1 - rho_last);
    return z;
  }

  // The remainder after a single rebound of speed v under a normal acceleration a back towards
  // the stop (flights 2v/a shrinking by the ratio e of rebound to impact speed).
  static zeno_estimate single_rebound(double speed, double acceleration, double e) {
    zeno_estimate z;
    z.ratio = std::clamp(e, 0.0, 0.999);
    z.remainder = acceleration > 0 ? 2 * speed / acceleration / (1 - z.ratio) : 0.0;
    z.error = z.remainder;
    return z;
  }

 private:
  struct firing {
    double t = 0, speed = 0;
  };
  std::array<firing, window> firings_{};
  std::size_t count_ = 0;
};

// The apex of the rebound, v^2 / (2 a), must stand well clear of the guard's rounding level and
// the flight, 2 v / a, well clear of the ulp of t, or the next crossing cannot be located (it may
// not even be seen). a: the normal acceleration back towards the stop (<= 0: it never returns).
inline bool rebound_resolvable(double speed, double acceleration, double guard_bound, double t) {
  constexpr double apex_margin = 1e4;    // apex >= this many rounding bounds of the guard
  constexpr double flight_margin = 1e5;  // flight >= this many ulps of t
  if (!(acceleration > 0)) return speed > 0 || acceleration < 0;
  if (!(speed > 0)) return false;
  const double apex = speed * speed / (2 * acceleration), flight = 2 * speed / acceleration;
  return apex > apex_margin * guard_bound &&
         flight > flight_margin * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t));
}

}  // namespace elgen::runtime
