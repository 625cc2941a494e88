#pragma once
// A model as read from its TOML file: names, symbols, expressions and defaults, validated.
// Every symbol of a model lives in one symbol table (`model::table`); symbols are created in a
// fixed order (t, parameters, coordinates, controls) so that GiNaC's term order, and with it
// every printed result, is the same on every run.

#include <ginac/ginac.h>

#include <string>
#include <vector>

namespace elgen {

struct parameter {
  std::string name;
  GiNaC::realsymbol symbol;
  double value = 0;  // default value, used in generated code only
  std::string unit;  // as the model file gives it (`m = { value = 30, unit = "kg" }`), or empty
  int line = 0;
};

struct coordinate {
  std::string name;
  GiNaC::realsymbol q, q_dot, q_ddot;
  double initial = 0;
  double velocity = 0;
  std::string unit;  // optional: labels figures (the velocity's is unit/s)
  int line = 0;
};

struct control {
  std::string name;
  GiNaC::realsymbol u, u_dot, u_ddot;
  GiNaC::realsymbol u_dddot;  // (only in the rate of a guard that reads u_ddot: a rope's force during a move)
  double initial = 0;
  std::string unit;
  int line = 0;
};

struct body {
  std::string name;  // optional; a [[point]] may be drawn from it
  GiNaC::ex mass;
  std::vector<GiNaC::ex> position;  // 2 or 3 components, the last one is up
  std::string mass_text;
  std::vector<std::string> position_text;
  int line = 0;
};

// A [[point]]: drawn in the mechanism pictures and animations only (not part of the dynamics),
// joined by a segment to `from` (a point's or body's name, "pivot" for the origin; empty: the
// previous point, the pivot for the first).
struct drawn_point {
  std::string name, from;
  std::vector<GiNaC::ex> position;  // 2 or 3 components, the last one is up
  int line = 0;
};

struct named_expression {
  std::string name;
  GiNaC::ex value;
  std::string text;  // as written in the model file
  int line = 0;
};

// A condition such as "theta2 > 0 && theta1_dot < 0": comparisons joined by && and ||.
struct condition {
  enum class kind { compare, all, any } type = kind::compare;
  std::string op;                // for compare: <, <=, >, >=, ==, !=
  GiNaC::ex lhs, rhs;            // for compare
  std::vector<condition> parts;  // for all / any
};

enum class crossing { rising, falling, both };

// An [[event]]: a guard g whose zero crossings in `direction` (and where `condition` holds)
// apply the effects, in this order: set (controls jump; the free coordinates jump as derived
// from [dL/dq_dot] = 0), impact (Newton's law along dg/dq), reset (explicit values, all
// evaluated on the pre-event state, overriding the derived ones), then terminal.
struct event {
  std::string name;
  int line = 0;
  GiNaC::ex guard;
  std::string guard_text;
  crossing direction = crossing::both;
  bool has_condition = false;
  condition when;
  std::string condition_text;
  std::vector<std::pair<std::size_t, GiNaC::ex>> reset;  // state index (q then q_dot) -> value
  std::vector<std::pair<std::size_t, GiNaC::ex>> set;    // control index -> value
  bool has_impact = false;
  GiNaC::ex restitution;
  bool terminal = false;
  bool has_move = false;  // set over a finite time: move = { duration = "tau" }
  GiNaC::ex move_duration;

  bool is_observer() const { return reset.empty() && set.empty() && !has_impact && !terminal; }
};

// A [[constraint]]: the force that holds a parameter or a control (a rope's length) at its
// value, derived from the model with it relaxed into a coordinate (constraints.hpp).
struct constraint {
  std::string name;           // the force's name
  std::string relax;          // the parameter or control held
  GiNaC::ex relaxed;          // its symbol
  bool unilateral = false;    // a rope: the force may not become negative (a rod: it may)
  GiNaC::ex restitution = 0;  // when a slack rope goes taut again
  // A model whose Lagrangian is a string gives its relaxed form: L with `relax` free to move, in
  // `relax` and its rate `<relax>_dot` (the `rate` symbol; a control's u_dot).
  std::string lagrangian_text;  // empty for [[body]] models (their positions give it)
  GiNaC::ex lagrangian, rate;
  int line = 0;
};

// An [[expect]] entry: a hand-derived result that `elgen check` compares with the derivation.
struct expectation {
  std::string what;   // acceleration.<q>, equation.<q>, momentum.<q>, energy,
                      // mass_matrix.<i>.<j>, jump.<event>.<variable>, output.<name>
  std::string value;  // as written; parsed by the checker (it may use dt(...) and q_ddot)
  std::string source;
  bool expected_differs = false;
  // Local names of the hand derivation (`where = { D = "m1 + m2 - ..." }`), in file order: the
  // value is read with these substituted, so a printed equation can be typed as printed.
  std::vector<std::pair<std::string, std::string>> where;
  // State variables fixed by the hand derivation's assumptions (`given = { length = "l - h" }`).
  std::vector<std::pair<std::string, std::string>> given;
  // For what = "frequencies": the equilibrium (`about = { theta1 = 0 }`), coordinates and controls.
  std::vector<std::pair<std::string, std::string>> about;
  // An asymptotic entry (`order = { eps = 2 }`): it agrees when the difference is O(eps^N) as eps
  // -> 0, eps a name of the entry's own (its `given` may then fix parameters, l1 = "eps*l2").
  std::string order_name;
  int order = 0;
  std::string note;  // shown beside the verdict in worksheets
  int line = 0;
};

// One figure of an experiment: columns of the trajectory (time, coordinates, velocities,
// controls, energy, outputs, contact_force) against `x`; x other than time is a phase portrait.
struct plot {
  std::string x = "time";
  std::vector<std::string> y;
  std::string title;
  int line = 0;
};

// An [[experiment]]: a run of the model that a worksheet shows (parameters and initial values
// override the model's defaults).
struct experiment {
  std::string name, title;
  std::vector<std::pair<std::string, double>> parameters;  // parameter -> value
  std::vector<std::pair<std::string, double>> initial;     // q, q_dot or control -> value
  double t_end = 0;
  double sample_dt = 0;  // 0: t_end / 2000
  double rtol = 1e-10, atol = 1e-10;
  std::string method = "dop853";
  bool slack_follow = false;  // `slack = "follow"`: a rope followed through its slack phases
  std::vector<plot> plots;    // empty: the coordinates against time and each phase portrait
  // A swept value (`sweep = { r = [0.5, 0.95, 48] }`): the experiment is one run per value,
  // count values from `from` to `to` evenly (as `elsim --sweep NAME=FROM:TO:COUNT`), and its
  // figures draw the section points (or the state at t_end) against the swept value.
  struct sweep_range {
    std::string name;  // a parameter, or a coordinate, velocity or control (an initial value)
    double from = 0, to = 0;
    int count = 0;
    int line = 0;
  };
  std::vector<sweep_range> sweep;  // none or one
  // `poincare = "EVENT"`: the figures draw the state just after each firing of EVENT (a
  // Poincaré section), as points; firings before `transient` are left out.
  std::string poincare;
  double transient = 0;
  // A branch of periodic orbits: `periodic_orbit = "EVENT"` with `continue = { A = [FROM, TO] }`
  // (elsim --periodic-orbit EVENT --continue A=FROM:TO), drawn with its stable and unstable parts
  // and its bifurcations over the brute-force diagram of the same range (`brute_force` runs of
  // elsim --sweep --poincare EVENT; 0: none).
  std::string periodic_orbit;
  sweep_range continued;      // count unused; name empty: no branch
  double period = 0;          // the orbit's period (models with explicit time)
  std::string period_scales;  // "inverse" or "proportional": the period follows the continued parameter
  int returns = 0;            // returns to the section per period (0: the seed chooses)
  double step = 0;            // the first step as a fraction of the range (0: elsim's default)
  bool switch_at_doubling = false;
  int brute_force = 40;
  bool is_branch() const { return !continued.name.empty(); }
  bool draws_points() const { return !sweep.empty() || !poincare.empty() || is_branch(); }
  int line = 0;
};

enum class lagrangian_form { lagrangian, kinetic_potential, bodies };

struct model {
  std::string file;  // as given to the reader, used in messages
  std::string name, title, description;

  GiNaC::realsymbol t{"t"};
  std::vector<parameter> parameters;
  std::vector<coordinate> coordinates;
  std::vector<control> controls;

  lagrangian_form form = lagrangian_form::lagrangian;
  GiNaC::ex lagrangian;                      // L = T - V, assembled from whichever form the file uses
  GiNaC::ex kinetic, potential;              // T and V (for the L form: T and V are not separated)
  std::vector<std::string> lagrangian_text;  // the lines as written, "L = ..." etc.
  std::vector<body> bodies;
  std::vector<drawn_point> points;
  GiNaC::ex gravity;
  int lagrangian_line = 0;

  GiNaC::ex dissipation;                      // Rayleigh function D(q, q_dot, t)
  std::vector<GiNaC::ex> generalized_forces;  // Q_k, one per coordinate
  std::string dissipation_text;
  std::vector<std::string> force_text;  // per coordinate, empty when absent
  int forces_line = 0;

  std::vector<named_expression> outputs;
  std::vector<event> events;
  std::vector<constraint> constraints;
  std::vector<expectation> expectations;
  std::vector<experiment> experiments;

  GiNaC::symtab table;  // every name an expression of this model may use

  std::size_t n() const { return coordinates.size(); }
};

// Reads and validates a model file; throws model_error naming file, line, item and rule.
model read_model(const std::string& path);

// The model file's defaults as a substitution: parameters, the initial state (coordinates,
// velocities, controls, control rates 0) and t = 0.
GiNaC::exmap initial_point(const model& m);

// A model file's bytes; throws model_error when it cannot be read.
std::string read_model_file(const std::string& path);

// The file name of a model read from standard input ("-" on the command line): messages name
// it so, and its name need not equal a file's stem.
inline const std::string standard_input_name = "<stdin>";

// The same from text already in memory; `file` is the name used in messages.
model parse_model(const std::string& text, const std::string& file);

// Every key the reader accepts, by section ("top level", "coordinate", "event", "impact", ...),
// in the order the messages list them; keys_of(section) is one section's.
const std::vector<std::pair<std::string, std::vector<std::string>>>& model_file_keys();
const std::vector<std::string>& keys_of(const std::string& section);

// Names a model may not use for its own items (functions, constants, generated-code names).
bool is_reserved_name(const std::string& name);

// Letters, digits and '_', not starting with a digit.
bool is_identifier(const std::string& s);

}  // namespace elgen
