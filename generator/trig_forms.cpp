#include "trig_forms.hpp"

#include <sstream>
#include <string>
#include <vector>

#include "canonical.hpp"
#include "polynomial.hpp"

namespace elgen {
namespace {

using namespace GiNaC;

bool is_sin(const GiNaC::ex& e) { return is_ex_the_function(e, sin); }
bool is_cos(const GiNaC::ex& e) { return is_ex_the_function(e, cos); }

GiNaC::ex sin_of(const GiNaC::ex& arg);
GiNaC::ex cos_of(const GiNaC::ex& arg);

// arg = a + b with a the first term, or arg = n x with n an integer >= 2: (a, b) to recurse on.
bool split_angle(const GiNaC::ex& arg, GiNaC::ex& a, GiNaC::ex& b) {
  if (GiNaC::is_a<GiNaC::add>(arg)) {
    a = arg.op(0);
    b = arg - a;
    return true;
  }
  if (GiNaC::is_a<GiNaC::mul>(arg)) {
    const GiNaC::ex last = arg.op(arg.nops() - 1);
    if (GiNaC::is_a<GiNaC::numeric>(last)) {
      const GiNaC::numeric n = GiNaC::ex_to<GiNaC::numeric>(last);
      if (n.is_integer() && n >= 2) {
        const GiNaC::ex x = arg / last;
        a = x;
        b = (n - 1) * x;
        return true;
      }
    }
  }
  return false;
}

// arg = c x with a negative number c.
bool negative(const GiNaC::ex& arg) {
  if (GiNaC::is_a<GiNaC::numeric>(arg)) return GiNaC::ex_to<GiNaC::numeric>(arg) < 0;
  if (!GiNaC::is_a<GiNaC::mul>(arg)) return false;
  const GiNaC::ex last = arg.op(arg.nops() - 1);
  return GiNaC::is_a<GiNaC::numeric>(last) && GiNaC::ex_to<GiNaC::numeric>(last).is_real() &&
         GiNaC::ex_to<GiNaC::numeric>(last) < 0;
}

GiNaC::ex sin_of(const GiNaC::ex& arg) {
  if (negative(arg)) return -sin_of(-arg);  // GiNaC leaves sin(-x) as it is
  GiNaC::ex a, b;
  if (split_angle(arg, a, b)) return GiNaC::expand(sin_of(a) * cos_of(b) + cos_of(a) * sin_of(b));
  return GiNaC::sin(arg);
}

GiNaC::ex cos_of(const GiNaC::ex& arg) {
  if (negative(arg)) return cos_of(-arg);
  GiNaC::ex a, b;
  if (split_angle(arg, a, b)) return GiNaC::expand(cos_of(a) * cos_of(b) - sin_of(a) * sin_of(b));
  return GiNaC::cos(arg);
}

struct angle_expander : GiNaC::map_function {
  GiNaC::ex operator()(const GiNaC::ex& e) override {
    if (is_sin(e)) return sin_of(GiNaC::expand(e.op(0).map(*this)));
    if (is_cos(e)) return cos_of(GiNaC::expand(e.op(0).map(*this)));
    return e.map(*this);
  }
};

GiNaC::ex swapped(const GiNaC::ex& f) { return is_sin(f) ? GiNaC::cos(f.op(0)) : GiNaC::sin(f.op(0)); }

std::string text_of(const GiNaC::ex& e) {
  std::ostringstream s;
  s << e;
  return s.str();
}

// c sin(x - y) or c cos(x - y) with x before y by name, so that the display does not depend on
// the order GiNaC happens to give the terms: sin(theta1 - theta2), never -sin(theta2 - theta1).
GiNaC::ex sine_of_difference(const GiNaC::ex& c, const GiNaC::ex& x, const GiNaC::ex& y) {
  return text_of(x) <= text_of(y) ? c * GiNaC::sin(x - y) : -c * GiNaC::sin(y - x);
}
GiNaC::ex cosine_of_difference(const GiNaC::ex& c, const GiNaC::ex& x, const GiNaC::ex& y) {
  return text_of(x) <= text_of(y) ? c * GiNaC::cos(x - y) : c * GiNaC::cos(y - x);
}

// t_i + t_j where t_i = c p q and t_j = r c p' q' (p', q' with sin and cos exchanged, r = ±1).
GiNaC::ex combined(const GiNaC::ex& c, const GiNaC::ex& p, const GiNaC::ex& q, int r) {
  const GiNaC::ex x = p.op(0), y = q.op(0);
  if (is_sin(p) && is_cos(q)) return r == 1 ? c * GiNaC::sin(x + y) : sine_of_difference(c, x, y);
  if (is_cos(p) && is_sin(q)) return r == 1 ? c * GiNaC::sin(x + y) : sine_of_difference(c, y, x);
  if (is_cos(p) && is_cos(q)) return r == 1 ? cosine_of_difference(c, x, y) : c * GiNaC::cos(x + y);
  return r == 1 ? cosine_of_difference(c, x, y) : -c * GiNaC::cos(x + y);  // sin sin
}

}  // namespace

GiNaC::ex expand_angles(const GiNaC::ex& e) {
  angle_expander expander;
  return expander(e);
}

GiNaC::ex trig_canonical(const GiNaC::ex& e) {
  polynomial_ring ring;
  bool changed = false;
  return ring.to_ex(ring.reduce_cosine_powers(ring.from_ex(GiNaC::expand(expand_angles(e))), changed));
}

bool vanishes_identically(const GiNaC::ex& e) {
  const GiNaC::ex n = GiNaC::numer(GiNaC::normal(expand_angles(e)));
  polynomial_ring ring;
  return ring.vanishes(ring.from_ex(GiNaC::expand(n)));
}

GiNaC::ex combine_angles(const GiNaC::ex& e) {
  const GiNaC::ex x = GiNaC::expand(e);
  if (!GiNaC::is_a<GiNaC::add>(x)) return x;
  std::vector<GiNaC::ex> terms;
  for (std::size_t i = 0; i < x.nops(); ++i) terms.push_back(x.op(i));
  std::vector<bool> used(terms.size(), false);
  GiNaC::ex out = 0;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    if (used[i]) continue;
    used[i] = true;
    const std::vector<GiNaC::ex> f = product_factors(terms[i]);
    bool done = false;
    for (std::size_t a = 0; a < f.size() && !done; ++a) {
      if (!is_sin(f[a]) && !is_cos(f[a])) continue;
      for (std::size_t b = a + 1; b < f.size() && !done; ++b) {
        if ((!is_sin(f[b]) && !is_cos(f[b])) || f[a].op(0).is_equal(f[b].op(0))) continue;
        const GiNaC::ex c = terms[i] / (f[a] * f[b]);
        const GiNaC::ex partner = c * swapped(f[a]) * swapped(f[b]);
        for (std::size_t j = i + 1; j < terms.size() && !done; ++j) {
          if (used[j]) continue;
          int r = 0;
          if (terms[j].is_equal(partner))
            r = 1;
          else if (terms[j].is_equal(-partner))
            r = -1;
          if (r == 0) continue;
          used[j] = true;
          out += combined(c, f[a], f[b], r);
          done = true;
        }
      }
    }
    if (!done) out += terms[i];
  }
  return out;
}

namespace {

GiNaC::ex oriented_angle(const GiNaC::ex& angle, bool& flipped) {
  canonical_order order;
  const GiNaC::ex a = GiNaC::expand(angle);
  flipped = GiNaC::is_a<GiNaC::add>(a)
                ? leads_negative(a, order)
                : GiNaC::is_a<GiNaC::mul>(a) && GiNaC::is_a<GiNaC::numeric>(a.op(a.nops() - 1)) &&
                      GiNaC::ex_to<GiNaC::numeric>(a.op(a.nops() - 1)).is_negative();
  return flipped ? GiNaC::ex(-a) : a;
}

GiNaC::ex trig(bool sine, const GiNaC::ex& angle) {
  bool flipped = false;
  const GiNaC::ex a = oriented_angle(angle, flipped);
  if (a.is_zero()) return sine ? 0 : 1;
  if (sine) return flipped ? -GiNaC::sin(a) : GiNaC::sin(a);
  return GiNaC::cos(a);
}

// The one sine or cosine factor of a term of a linearized expression, if any.
bool trig_factor(const GiNaC::ex& term, bool& sine, GiNaC::ex& angle, GiNaC::ex& rest) {
  rest = 1;
  bool found = false;
  for (const GiNaC::ex& f : product_factors(term)) {
    if (!found && (is_sin(f) || is_cos(f))) {
      sine = is_sin(f);
      angle = f.op(0);
      found = true;
    } else {
      rest *= f;
    }
  }
  return found;
}

// A linearized expression times sin or cos of `angle`, linearized again.
GiNaC::ex times_trig(const GiNaC::ex& linear, bool sine, const GiNaC::ex& angle) {
  GiNaC::ex out = 0;
  const GiNaC::ex x = GiNaC::expand(linear);
  for (const GiNaC::ex& t :
       GiNaC::is_a<GiNaC::add>(x) ? std::vector<GiNaC::ex>(x.begin(), x.end()) : std::vector<GiNaC::ex>{x}) {
    bool s = false;
    GiNaC::ex b, rest;
    if (!trig_factor(t, s, b, rest)) {
      out += t * trig(sine, angle);
      continue;
    }
    const GiNaC::ex a = angle, sum = a + b, diff = a - b;
    GiNaC::ex product;
    if (sine && s)
      product = (trig(false, diff) - trig(false, sum)) / 2;
    else if (!sine && !s)
      product = (trig(false, diff) + trig(false, sum)) / 2;
    else if (sine && !s)
      product = (trig(true, sum) + trig(true, diff)) / 2;
    else
      product = (trig(true, sum) - trig(true, diff)) / 2;
    out += rest * product;
  }
  return GiNaC::expand(out);
}

}  // namespace

GiNaC::ex linearize_angles(const GiNaC::ex& e) {
  const GiNaC::ex x = GiNaC::expand(e);
  GiNaC::ex out = 0;
  for (const GiNaC::ex& t :
       GiNaC::is_a<GiNaC::add>(x) ? std::vector<GiNaC::ex>(x.begin(), x.end()) : std::vector<GiNaC::ex>{x}) {
    GiNaC::ex linear = 1;
    for (const GiNaC::ex& f : product_factors(t)) {
      if (is_sin(f) || is_cos(f)) {
        linear = times_trig(linear, is_sin(f), f.op(0));
      } else if (GiNaC::is_a<GiNaC::power>(f) && (is_sin(f.op(0)) || is_cos(f.op(0))) &&
                 GiNaC::is_a<GiNaC::numeric>(f.op(1)) && GiNaC::ex_to<GiNaC::numeric>(f.op(1)).is_pos_integer() &&
                 GiNaC::ex_to<GiNaC::numeric>(f.op(1)) <= 16) {
        for (int k = 0; k < GiNaC::ex_to<GiNaC::numeric>(f.op(1)).to_int(); ++k)
          linear = times_trig(linear, is_sin(f.op(0)), f.op(0).op(0));
      } else {
        linear *= f;
      }
    }
    out += linear;
  }
  return GiNaC::expand(out);
}

std::vector<GiNaC::ex> product_factors(const GiNaC::ex& e) {
  std::vector<GiNaC::ex> f;
  if (GiNaC::is_a<GiNaC::mul>(e))
    for (std::size_t i = 0; i < e.nops(); ++i) f.push_back(e.op(i));
  else
    f.push_back(e);
  return f;
}

std::size_t term_count(const GiNaC::ex& e) {
  const GiNaC::ex x = GiNaC::expand(e);
  if (x.is_zero()) return 0;
  return GiNaC::is_a<GiNaC::add>(x) ? x.nops() : 1;
}

}  // namespace elgen
