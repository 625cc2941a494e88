#pragma once
// The tests' pendulum on a rope with its tension declared as a [[constraint]]: a point mass m on
// a rope of length l, started at theta0 (the tension by hand: m (l theta_dot^2 + g cos theta)).

#include <string>

namespace elgen::testing {

// unilateral: a rope (true) or a rod (false); theta_dot0: the initial angular velocity.
inline std::string rope_tension_model(const std::string& name, const std::string& theta0, bool unilateral = true,
                                      const std::string& theta_dot0 = "0") {
  return "name = \"" + name + R"toml("
[parameters]
m = 2
g = 9.8
l = 1.5
[coordinates]
theta = { initial = )toml" +
         theta0 + ", velocity = " + theta_dot0 + R"toml( }
[[body]]
mass = "m"
position = ["l*sin(theta)", "-l*cos(theta)"]
[[constraint]]
name = "tension"
relax = "l"
unilateral = )toml" +
         std::string(unilateral ? "true" : "false") + "\n";
}

}  // namespace elgen::testing
