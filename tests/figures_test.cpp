// The worksheets' figure data: thinned curves stay within a pixel, curves break at jumps with
// the exact values before and after, one marker set per event, labels from the symbols.
#include "figures.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "mechanism.hpp"
#include "model.hpp"
#include "model_error.hpp"

using namespace elgen;
using ::testing::HasSubstr;

namespace {

double distance_to_polyline(const plot_point& p, const polyline& line) {
  double best = INFINITY;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const plot_point a = line[i], b = line[i + 1];
    const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
    const double t = l2 > 0 ? std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(p.x - a.x - t * dx, p.y - a.y - t * dy));
  }
  return best;
}

std::string cell(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

}  // namespace

TEST(figures, a_thinned_circle_keeps_few_points_and_stays_within_the_tolerance) {
  polyline circle;
  for (int i = 0; i <= 20000; ++i) {
    const double a = 2 * M_PI * i / 20000;
    circle.push_back({std::cos(a), 3 * std::sin(a)});  // axes of different ranges
  }
  const polyline thin = simplify_polyline(circle, 2, 6, 1e-3);
  EXPECT_LT(thin.size(), 200u);
  EXPECT_GT(thin.size(), 20u);
  for (const auto& p : circle) {
    // Distances in axis units: scale back before measuring.
    polyline scaled;
    for (const auto& q : thin) scaled.push_back({q.x / 2, q.y / 6});
    ASSERT_LE(distance_to_polyline({p.x / 2, p.y / 6}, scaled), 1e-3 + 1e-12);
    break;  // one point checked the slow way; all below at once
  }
  double worst = 0;
  polyline scaled;
  for (const auto& q : thin) scaled.push_back({q.x / 2, q.y / 6});
  for (std::size_t i = 0; i < circle.size(); i += 7)
    worst = std::max(worst, distance_to_polyline({circle[i].x / 2, circle[i].y / 6}, scaled));
  EXPECT_LE(worst, 1e-3 + 1e-12);
  EXPECT_EQ(thin.front().x, circle.front().x);
  EXPECT_EQ(thin.back().y, circle.back().y);
}

// A ball bouncing at t = 1: the velocity jumps from -g to +e g. The curve of z_dot stops at the
// value before the impact and starts again at the value after it; the energy is E - E0.
TEST(figures, curves_break_at_jumps_with_the_values_before_and_after) {
  csv_table trajectory;
  trajectory.header = {"time", "z", "z_dot", "energy"};
  for (int i = 0; i <= 20; ++i) {
    const double t = i * 0.1;
    const double v = t < 1 ? -9.8 * t : 0.5 * 9.8 - 9.8 * (t - 1);
    const double z = t < 1 ? 4.9 * (1 - t * t) : 0.5 * 9.8 * (t - 1) - 4.9 * (t - 1) * (t - 1);
    trajectory.rows.push_back({cell(t), cell(z), cell(v), cell(t < 1 ? 48.0 : 12.0)});
  }
  csv_table events;
  events.header = {"index", "time", "event", "energy_before", "energy_after", "z", "z_dot", "z_before", "z_dot_before"};
  events.rows.push_back({"1", "1", "floor", "48", "12", "0", cell(0.5 * 9.8), "0", cell(-9.8)});
  events.rows.push_back({"2", "1.5", "apex", "12", "12", "0.6", "0", "0.6", "0"});  // observer: no jump
  plot p;
  p.x = "time";
  p.y = {"z_dot", "energy"};
  const figure_data f = make_figure_data(p, trajectory, events);
  ASSERT_EQ(f.curves.size(), 2u);
  const figure_curve& v = f.curves[0];
  ASSERT_EQ(v.pieces.size(), 2u);  // the observer does not break the line
  EXPECT_DOUBLE_EQ(v.pieces[0].back().x, 1.0);
  EXPECT_DOUBLE_EQ(v.pieces[0].back().y, -9.8);
  EXPECT_DOUBLE_EQ(v.pieces[1].front().x, 1.0);
  EXPECT_DOUBLE_EQ(v.pieces[1].front().y, 4.9);
  for (const auto& pt : v.pieces[0]) EXPECT_LE(pt.x, 1.0);
  for (const auto& pt : v.pieces[1]) EXPECT_GE(pt.x, 1.0);
  // Energy relative to its first value: 0 before the impact, -36 after.
  EXPECT_DOUBLE_EQ(f.energy_reference, 48.0);
  EXPECT_DOUBLE_EQ(f.curves[1].pieces[0].front().y, 0.0);
  EXPECT_DOUBLE_EQ(f.curves[1].pieces[1].front().y, -36.0);
  // One marker set per event, with the points before each firing on both curves.
  ASSERT_EQ(f.markers.size(), 2u);
  EXPECT_EQ(f.markers[0].event, "floor");
  ASSERT_EQ(f.markers[0].points.size(), 2u);
  EXPECT_DOUBLE_EQ(f.markers[0].points[0].y, -9.8);
  EXPECT_DOUBLE_EQ(f.markers[0].points[1].y, 0.0);
  EXPECT_EQ(f.markers[1].event, "apex");
  // The data: one block per curve and per event, a blank line between a curve's pieces.
  const std::string text = figure_data_text(f);
  EXPECT_THAT(text, HasSubstr("1 -9.8\n\n1 4.9\n"));
  EXPECT_THAT(text, HasSubstr("\n\n\n# floor\n"));
}

TEST(figures, axis_labels_come_from_the_symbols_and_units) {
  const model m = parse_model(R"toml(name = "m"
[parameters]
g = { value = 9.8, unit = "m/s^2" }
[coordinates]
theta1 = { initial = 0.1, unit = "rad" }
length = 2
[lagrangian]
L = "1/2*theta1_dot^2 + 1/2*length_dot^2 - g*length"
[outputs]
pull_force = "g"
)toml",
                              "m.toml");
  EXPECT_EQ(m.parameters[0].unit, "m/s^2");
  EXPECT_EQ(axis_label(m, "theta1"), "θ_{1} (rad)");
  EXPECT_EQ(axis_label(m, "theta1_dot"), "θ\xCC\x87_{1} (rad/s)");
  EXPECT_EQ(axis_label(m, "length"), "length");
  EXPECT_EQ(axis_label(m, "length_dot"), "d(length)/dt");
  EXPECT_EQ(axis_label(m, "energy"), "E − E_0");
  EXPECT_EQ(axis_label(m, "time"), "t (s)");
  EXPECT_EQ(axis_label(m, "pull_force"), "pull\\_force");
  EXPECT_EQ(axis_label(m, "g"), "g (m/s^2)");  // a swept parameter
}

TEST(figures, distinct_points_drop_only_what_coincides_on_the_figure) {
  // On a unit square at resolution 1e-3: points 1e-5 apart are one, 1e-2 apart are two.
  const polyline points = {{0, 0}, {1, 1}, {0.5, 0.5}, {0.5 + 1e-5, 0.5 - 1e-5}, {0.51, 0.5}, {0, 0}, {1, 1}};
  const polyline kept = distinct_points(points, 1e-3);
  ASSERT_EQ(kept.size(), 4u);
  EXPECT_EQ(kept[2].x, 0.5);
  EXPECT_EQ(kept[3].x, 0.51);
  // A single column of points (zero width) is kept by its heights.
  EXPECT_EQ(distinct_points({{2, 0}, {2, 1}, {2, 1}}, 1e-3).size(), 2u);
  EXPECT_TRUE(distinct_points({}, 1e-3).empty());
}

TEST(figures, sweep_points_take_the_swept_column_and_leave_out_the_transient) {
  // A sweep over an initial value: its first column has the name of a state column.
  csv_table rows;
  rows.header = {"theta_dot", "time", "theta", "theta_dot", "energy", "contact_force"};
  rows.rows = {{"0.5", "1", "0.1", "-3", "2", "nan"},  // before the transient
               {"0.5", "6", "0.2", "-4", "2", "nan"},
               {"1", "7", "0.3", "nan", "2", "nan"},  // no value: left out
               {"1", "8", "0.4", "-5", "2.5", "nan"}};
  plot p;
  p.x = "theta_dot";
  p.y = {"theta_dot", "theta"};
  const figure_data f = make_points_figure_data(p, rows, "theta_dot", 5.0);
  EXPECT_TRUE(f.points);
  ASSERT_EQ(f.curves.size(), 2u);
  ASSERT_EQ(f.curves[0].pieces.size(), 1u);
  const polyline& v = f.curves[0].pieces[0];
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].x, 0.5);
  EXPECT_EQ(v[0].y, -4);  // the run's theta_dot, not the swept value
  EXPECT_EQ(v[1].x, 1);
  EXPECT_EQ(v[1].y, -5);
  ASSERT_EQ(f.curves[1].pieces.at(0).size(), 3u);
  EXPECT_EQ(f.curves[1].pieces[0][1].y, 0.3);
  // A single run's section: x is a column of its own; without a transient every row counts.
  plot phase;
  phase.x = "theta";
  phase.y = {"energy"};
  const figure_data g = make_points_figure_data(phase, rows, "", 0.0);
  ASSERT_EQ(g.curves.at(0).pieces.at(0).size(), 4u);
  EXPECT_EQ(g.curves[0].pieces[0][3].y, 2.5);  // the energy itself, no E0 subtracted
  // The script draws points.
  const model m = parse_model("name = \"m\"\n[coordinates]\ntheta = 0\n[lagrangian]\nL = \"theta_dot^2\"\n", "m.toml");
  EXPECT_THAT(figure_script(m, phase, g, "out.svg", "out.dat", "c"), HasSubstr("with points"));
  EXPECT_THAT(figure_script(m, phase, g, "out.svg", "out.dat", "c"), HasSubstr("set ylabel 'E'"));
}

// A branch's figure: stable parts solid and unstable ones dashed (a segment is stable when
// neither end is unstable and one is stable), one line per return, a doubled branch's two lines
// both drawn from the doubling point, the bifurcations marked by label, the brute-force points
// behind; its multipliers' moduli broken where the returns change.
TEST(figures, a_branch_is_drawn_by_stability_and_return_with_its_bifurcations) {
  csv_table branch, sections, brute;
  branch.header = {"A",      "period", "returns", "y",         "mu1_re", "mu1_im",
                   "mu2_re", "mu2_im", "stable",  "stability", "label"};
  branch.rows = {{"1", "2", "1", "0", "0.5", "0", "0.2", "0", "1", "stable", ""},
                 {"2", "2", "1", "0", "-1", "0", "0.2", "0", "0", "neutral", "period_doubling"},
                 {"3", "4", "2", "0", "0.9", "0", "0.1", "0", "1", "stable", ""},
                 {"4", "4", "2", "0", "-1.5", "0", "0.1", "0", "0", "unstable", ""},
                 {"5", "4", "2", "0", "-2", "0", "0.1", "0", "0", "unstable", "end"}};
  sections.header = {"A", "point", "return", "time", "y", "y_dot", "stable"};
  sections.rows = {{"1", "1", "1", "0", "10", "0", "1"}, {"2", "2", "1", "0", "20", "0", "0"},
                   {"3", "3", "1", "0", "31", "0", "1"}, {"3", "3", "2", "0", "29", "0", "1"},
                   {"4", "4", "1", "0", "42", "0", "0"}, {"4", "4", "2", "0", "38", "0", "0"},
                   {"5", "5", "1", "0", "53", "0", "0"}, {"5", "5", "2", "0", "47", "0", "0"}};
  brute.header = {"A", "time", "y", "y_dot"};
  brute.rows = {{"1", "1", "99", "0"}, {"1", "6", "10", "0"}, {"3", "7", "31", "0"}};
  plot p;
  p.x = "A";
  p.y = {"y"};
  const figure_data f = make_branch_figure_data(p, sections, branch, brute, 5.0);
  ASSERT_EQ(f.curves.size(), 3u);
  EXPECT_EQ(f.curves[0].style, "brute_force");
  ASSERT_EQ(f.curves[0].pieces.at(0).size(), 2u);  // the row before the transient left out
  EXPECT_EQ(f.curves[0].pieces[0][0].y, 10);
  const figure_curve &stable = f.curves[1], &unstable = f.curves[2];
  EXPECT_EQ(stable.style, "stable");
  EXPECT_EQ(unstable.style, "unstable");
  // Stable: 1 -> 2 (stable to neutral), then both returns from the doubling point to A = 3;
  // unstable: 3 -> 4 (stable to unstable is not stable) and on to 5, per return.
  ASSERT_EQ(stable.pieces.size(), 3u);
  EXPECT_EQ(stable.pieces[0], (polyline{{1, 10}, {2, 20}}));
  EXPECT_EQ(stable.pieces[1], (polyline{{2, 20}, {3, 31}}));
  EXPECT_EQ(stable.pieces[2], (polyline{{2, 20}, {3, 29}}));
  ASSERT_EQ(unstable.pieces.size(), 2u);
  EXPECT_EQ(unstable.pieces[0], (polyline{{3, 31}, {4, 42}, {5, 53}}));
  EXPECT_EQ(unstable.pieces[1], (polyline{{3, 29}, {4, 38}, {5, 47}}));
  ASSERT_EQ(f.markers.size(), 1u);  // "end" is not a bifurcation
  EXPECT_EQ(f.markers[0].event, "period doubling");
  EXPECT_EQ(f.markers[0].points, (polyline{{2, 20}}));
  const figure_data moduli = make_multiplier_figure_data("A", branch);
  ASSERT_EQ(moduli.curves.size(), 3u);  // |mu_1|, |mu_2|, the guide |mu| = 1
  EXPECT_EQ(moduli.curves[0].pieces.size(), 2u) << "broken where the returns change";
  EXPECT_EQ(moduli.curves[0].pieces[1].back().y, 2);
  EXPECT_EQ(moduli.curves[2].style, "reference");
  EXPECT_EQ(moduli.curves[2].pieces.at(0), (polyline{{1, 1}, {5, 1}}));
  EXPECT_EQ(moduli.markers.at(0).points, (polyline{{2, 1}}));  // the critical multiplier
  const model m =
      parse_model("name = \"m\"\n[parameters]\nA = 1\n[coordinates]\ny = 0\n[lagrangian]\nL = \"y_dot^2\"\n", "m.toml");
  const std::string script = figure_script(m, p, f, "out.svg", "out.dat", "c");
  EXPECT_THAT(script, HasSubstr("dt 2"));  // dashed unstable parts
  EXPECT_THAT(script, HasSubstr("title 'stable'"));
  EXPECT_THAT(figure_script(m, p, moduli, "out.svg", "out.dat", "c"), HasSubstr("set ylabel '|μ|'"));
}

// Mechanism pictures: a chain from the pivot through the bodies, or the [[point]]s' segments;
// the frames' positions are the bodies' at each row.
TEST(mechanism, shapes_frames_and_the_strip) {
  const model chain = parse_model(R"toml(name = "m"
[parameters]
g = 9.8
[coordinates]
a = 0.3
b = 0.1
[[body]]
mass = "1"
position = ["sin(a)", "-cos(a)"]
[[body]]
mass = "1"
position = ["sin(a) + sin(b)", "-cos(a) - cos(b)"]
)toml",
                                  "m.toml");
  const mechanism_shape s = shape_of(chain);
  EXPECT_EQ(s.segments, (std::vector<std::pair<int, int>>{{-1, 0}, {0, 1}}));
  EXPECT_EQ(s.discs, (std::vector<int>{0, 1}));
  csv_table data;
  data.header = {"time", "a", "b", "a_dot", "b_dot", "energy"};
  data.rows = {{"0", "0.3", "0.1", "0", "0", "0"}, {"1", "-0.2", "0.5", "0", "0", "0"}};
  const auto frames = mechanism_frames(chain, {}, data);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_DOUBLE_EQ(frames[1].x[1], std::sin(-0.2) + std::sin(0.5));
  EXPECT_DOUBLE_EQ(frames[1].z[0], -std::cos(-0.2));
  const std::string svg = mechanism_strip_svg(chain, frames, csv_table{}, 2);
  EXPECT_THAT(svg, HasSubstr("t = 0<"));
  EXPECT_THAT(svg, HasSubstr("t = 1<"));
  EXPECT_EQ(std::count(svg.begin(), svg.end(), '\n') > 5, true);

  const model drawn = parse_model(R"toml(name = "m"
[parameters]
g = 9.8
l = 2
[coordinates]
theta = 0.3
[lagrangian]
L = "1/2*l^2*theta_dot^2 + g*l*cos(theta)"
[[point]]
name = "seat"
position = ["l*sin(theta)", "-l*cos(theta)"]
[[point]]
position = ["l*sin(theta) + 0.3", "-l*cos(theta)"]
[[point]]
position = ["0.5*l*sin(theta)", "-0.5*l*cos(theta)"]
from = "pivot"
)toml",
                                  "m.toml");
  const mechanism_shape d = shape_of(drawn);
  EXPECT_EQ(d.segments, (std::vector<std::pair<int, int>>{{-1, 0}, {0, 1}, {-1, 2}}));
  EXPECT_TRUE(d.discs.empty());
}

TEST(mechanism, a_point_from_an_unknown_name_is_refused) {
  EXPECT_THROW(parse_model(R"toml(name = "m"
[parameters]
g = 9.8
[coordinates]
theta = 0.3
[lagrangian]
L = "1/2*theta_dot^2 + g*cos(theta)"
[[point]]
position = ["sin(theta)", "-cos(theta)"]
from = "seet"
)toml",
                           "m.toml"),
               model_error);
}
