// The command lines: results and messages of elgen and elsim.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "process_support.hpp"

using ::testing::HasSubstr;

namespace {

using process_support::run;

const std::string elgen = ELGEN_EXE, elsim = ELSIM_EXE, models = ELGEN_MODELS_DIR;

std::string temp_path(const std::string& name) { return std::string(::testing::TempDir()) + "/" + name; }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A command's exit status and messages with its standard output on a full disk.
process_support::process_result run_into_full_disk(const std::string& command) {
  return run("{ " + command + " > /dev/full; }");
}

}  // namespace

// Output that cannot be written is never a success: every command and mode, exit status 1 and
// a message (issue: derive, check, --describe, --list and --periodic-orbit said nothing, exit 0).
TEST(cli, every_output_on_a_full_disk_is_exit_1_with_a_message) {
  const std::string pendulum = models + "/simple_pendulum.toml", swing = models + "/seated_swing.toml";
  for (const std::string& command : std::vector<std::string>{
           elgen + " derive " + pendulum, elgen + " derive " + pendulum + " --format latex",
           elgen + " derive " + pendulum + " --format json", elgen + " check " + swing,
           elgen + " check " + swing + " --format json", elgen + " help", elsim + " --list",
           elsim + " simple_pendulum --describe", elsim + " simple_pendulum --describe --format json",
           elsim + " simple_pendulum --t-end 1", elsim + " bouncing_ball --poincare floor --t-end 3",
           elsim + " simple_pendulum --sweep l=1:2:3", elsim + " bouncing_ball --sensitivity --t-end 0.5"}) {
    const auto r = run_into_full_disk(command);
    EXPECT_EQ(r.status, 1) << command << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr("failed")) << command;
  }
  // Files on a full disk.
  for (const std::string& command :
       std::vector<std::string>{elsim + " bouncing_ball --t-end 1 --output /dev/null --events /dev/full",
                                elsim + " simple_pendulum --sweep l=1:2:3 --output /dev/full"}) {
    const auto r = run(command);
    EXPECT_EQ(r.status, 1) << command << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr("/dev/full")) << command;
  }
  // A generated header or a worksheet that cannot be written.
  const std::string dir = temp_path("full_disk");
  run("rm -rf " + dir + " && mkdir -p " + dir + "/ws && touch " + dir + "/file && ln -s /dev/full " + dir +
      "/ws/simple_pendulum.md");
  const auto header = run(elgen + " generate " + pendulum + " --output-dir " + dir + "/file/sub");
  EXPECT_EQ(header.status, 1) << header.output;
  EXPECT_THAT(header.output, HasSubstr("file/sub"));
  const auto sheet = run(elgen + " worksheet " + pendulum + " --no-experiments --output-dir " + dir + "/ws");
  EXPECT_EQ(sheet.status, 1) << sheet.output;
  EXPECT_THAT(sheet.output, HasSubstr("simple_pendulum.md: No space left on device"));
}

TEST(elgen_cli, derive_prints_text_latex_and_json) {
  const auto text = run(elgen + " derive " + models + "/spherical_pendulum.toml");
  EXPECT_EQ(text.status, 0) << text.output;
  EXPECT_THAT(text.output, HasSubstr("cyclic coordinates:"));
  EXPECT_THAT(text.output, HasSubstr("phi: p_phi = "));
  const auto latex = run(elgen + " derive " + models + "/simple_pendulum.toml --format latex");
  EXPECT_EQ(latex.status, 0);
  EXPECT_THAT(latex.output, HasSubstr("\\begin{align*}"));
  EXPECT_THAT(latex.output, HasSubstr("\\sin\\left(\\theta\\right)"));
  const auto json = run(elgen + " derive " + models + "/orthogonal_pendulum.toml --format json");
  EXPECT_EQ(json.status, 0);
  for (const char* key :
       {"\"name\": \"orthogonal_pendulum\"", "\"coordinates\": [\"theta1\", \"theta2\"]", "\"controls\": []",
        "\"parameters\": {\"g\": 9.8", "\"lagrangian\":", "\"mass_matrix\": [[", "\"forcing\": [",
        "\"accelerations\": {\"theta1\":", "\"momenta\": {", "\"energy\":", "\"events\": []"})
    EXPECT_THAT(json.output, HasSubstr(key));
}

TEST(elgen_cli, model_errors_name_the_file_and_line) {
  const std::string bad = temp_path("bad_model.toml");
  std::ofstream(bad) << "name = \"bad_model\"\n[coordinates]\nx = 0\n[lagrangian]\nL = \"x_dot^2 + y\"\n";
  const auto r = run(elgen + " derive " + bad);
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("bad_model.toml:5: [lagrangian] L: unknown symbol 'y'"));
  const auto g = run(elgen + " generate " + bad + " --output-dir " + temp_path("out"));
  EXPECT_EQ(g.status, 1);
}

TEST(elgen_cli, generate_writes_the_header) {
  const std::string dir = temp_path("gen");
  const auto r = run(elgen + " generate " + models + "/simple_pendulum.toml --output-dir " + dir);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(read_file(dir + "/simple_pendulum.hpp"), HasSubstr("struct simple_pendulum {"));
}

TEST(elgen_cli, check_prints_verdicts_and_exits_1_on_an_unexpected_difference) {
  const std::string good = temp_path("good_check.toml"), bad = temp_path("bad_check.toml");
  const std::string model = R"toml([parameters]
g = 9.8
l = 1
[coordinates]
theta = 0.1
[lagrangian]
L = "1/2*l^2*theta_dot^2 + g*l*cos(theta)"
[[expect]]
what = "equation.theta"
value = "l*theta_ddot + g*sin(theta) = 0"
source = "book (2.1)"
[[expect]]
what = "acceleration.theta"
value = "g/l*sin(theta)"
source = "student"
)toml";
  std::ofstream(good) << "name = \"good_check\"\n" << model << "expected = \"differs\"\n";
  std::ofstream(bad) << "name = \"bad_check\"\n" << model;
  const auto ok = run(elgen + " check " + good);
  EXPECT_EQ(ok.status, 0) << ok.output;
  EXPECT_THAT(ok.output, HasSubstr("book (2.1): equation.theta: agrees\n"));
  EXPECT_THAT(ok.output, HasSubstr("student: acceleration.theta: differs (as expected)\n"));
  EXPECT_THAT(ok.output, HasSubstr("difference (hand - generated) = 2*g*sin(theta)/l"));
  const auto fails = run(elgen + " check " + bad);
  EXPECT_EQ(fails.status, 1);
  const auto json = run(elgen + " check " + bad + " --format json");
  EXPECT_EQ(json.status, 1);
  EXPECT_THAT(json.output, HasSubstr("\"unexpected\": true"));
}

TEST(elsim_cli, lists_every_shipped_model) {
  const auto r = run(elsim + " --list");
  EXPECT_EQ(r.status, 0);
  for (const char* m : {"simple_pendulum", "double_pendulum", "spherical_pendulum", "damped_driven_pendulum",
                        "planar_chain", "orthogonal_pendulum", "seated_swing", "standing_swing", "furze_pivot",
                        "furze_pivot_impact", "bouncing_ball", "double_pendulum_wall"})
    EXPECT_THAT(r.output, HasSubstr(m));
}

TEST(elsim_cli, writes_the_trajectory_csv) {
  const std::string csv = temp_path("traj.csv");
  const auto r = run(elsim +
                     " orthogonal_pendulum --t-end 1 --sample-dt 0.25 --rtol 1e-9 --atol 1e-9"
                     " --method dopri5 --output " +
                     csv +
                     " --param m1=50 --initial theta1=-0.4"
                     " --initial theta2_dot=-1.5");
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream lines(read_file(csv));
  std::string header, first, line, last;
  std::getline(lines, header);
  std::getline(lines, first);
  int rows = 1;
  while (std::getline(lines, line)) last = line, ++rows;
  EXPECT_EQ(header, "time,theta1,theta2,theta1_dot,theta2_dot,energy,height");
  EXPECT_THAT(first, ::testing::StartsWith("0,-0.4,1.2566606,0.047522,-1.5,"));
  EXPECT_EQ(rows, 5);  // 0, 0.25, 0.5, 0.75, 1
  EXPECT_THAT(last, ::testing::StartsWith("1,"));
  EXPECT_THAT(r.output, HasSubstr("orthogonal_pendulum: completed at t = 1"));
}

TEST(elsim_cli, last_row_is_at_t_end_even_off_the_sample_grid) {
  const std::string csv = temp_path("traj2.csv");
  const auto r = run(elsim + " simple_pendulum --t-end 0.35 --sample-dt 0.1 --output " + csv);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string text = read_file(csv);
  EXPECT_THAT(text, HasSubstr("\n0.30000000000000004,"));
  EXPECT_THAT(text, HasSubstr("\n0.35,"));
}

TEST(elsim_cli, bad_arguments_get_clear_messages) {
  struct {
    std::string args, message;
  } cases[] = {
      {"no_such_model", "unknown model 'no_such_model' (models: "},
      {"simple_pendulum --param x=1",
       "--param x=1: 'x' is not a parameter of model 'simple_pendulum' (parameters: g, l, m)"},
      {"simple_pendulum --param g=abc", "--param g=abc: 'abc' is not a finite number"},
      {"simple_pendulum --param g", "--param g: expected name=value"},
      {"simple_pendulum --initial phi=1", "'phi' is not a coordinate, velocity or control of model 'simple_pendulum'"},
      {"simple_pendulum --t-end -1", "--t-end must be greater than the start time"},
      {"simple_pendulum --rtol 0", "--rtol must be a positive number"},
      {"simple_pendulum --atol -1", "--atol must be a positive number"},
      {"simple_pendulum --method euler", "--method"},
      {"simple_pendulum --t-end abc", "--t-end"},
      {"simple_pendulum --output /nonexistent/dir/x.csv", "cannot open '/nonexistent/dir/x.csv' for writing"},
  };
  for (const auto& c : cases) {
    const auto r = run(elsim + " " + c.args);
    EXPECT_NE(r.status, 0) << c.args;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
  }
}

TEST(elsim_cli, writes_the_event_log) {
  const std::string events = temp_path("events.csv"), traj = temp_path("traj3.csv");
  const auto r = run(elsim + " seated_swing --t-end 4 --output " + traj + " --events " + events);
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream lines(read_file(events));
  std::string header, first;
  std::getline(lines, header);
  std::getline(lines, first);
  EXPECT_EQ(header,
            "index,time,event,energy_before,energy_after,theta,theta_dot,phi,theta_before,"
            "theta_dot_before,phi_before,zeno_impacts,zeno_remainder");
  EXPECT_THAT(first, ::testing::StartsWith("1,"));
  EXPECT_THAT(first, HasSubstr(",sit_up,"));
  EXPECT_THAT(read_file(traj), ::testing::StartsWith("time,theta,theta_dot,phi,energy,tension\n"));
}

TEST(elsim_cli, max_events_stops_with_a_message_and_keeps_the_output) {
  const std::string traj = temp_path("traj4.csv");
  const auto r = run(elsim + " bouncing_ball --t-end 3 --max-events 2 --output " + traj);
  EXPECT_EQ(r.status, 3);
  EXPECT_THAT(r.output, HasSubstr("the run stopped: more than --max-events = 2 events"));
  EXPECT_THAT(read_file(traj), HasSubstr("\n0.5,"));  // rows up to the stop are kept
}

TEST(elsim_cli, zeno_stop_ends_the_run_at_the_accumulation_point) {
  // The bouncing ball reaches its Zeno point near t = 4.07: with --zeno stop the run ends there.
  const std::string traj = temp_path("traj5.csv"), events = temp_path("events5.csv");
  const auto r = run(elsim + " bouncing_ball --t-end 5 --zeno stop --output " + traj + " --events " + events);
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.output, HasSubstr("bouncing_ball: Zeno at t = 4.06578556"));
  EXPECT_THAT(r.output, HasSubstr("impacts of 'floor' accumulate (Zeno) at t = 4.06578556"));
  std::istringstream lines(read_file(traj));
  std::string line, last;
  while (std::getline(lines, line)) last = line;
  EXPECT_THAT(last, ::testing::StartsWith("4.06578556307"));
  const double z = std::stod(last.substr(last.find(',') + 1));
  EXPECT_GT(z, -1e-12);  // not through the floor
  EXPECT_THAT(read_file(events), HasSubstr(",zeno:floor,"));
}

TEST(elsim_cli, zeno_follow_keeps_the_ball_on_the_floor_and_logs_the_contact_force) {
  const std::string traj = temp_path("traj6.csv"), events = temp_path("events6.csv");
  const auto r = run(elsim + " bouncing_ball --t-end 5 --output " + traj + " --events " + events);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("bouncing_ball: completed at t = 5"));
  const std::string text = read_file(traj);
  EXPECT_THAT(text, ::testing::StartsWith("time,z,z_dot,energy,contact_force\n"));
  std::istringstream lines(text);
  std::string line, last;
  while (std::getline(lines, line)) last = line;
  EXPECT_THAT(last, ::testing::StartsWith("5,"));
  EXPECT_THAT(last, ::testing::EndsWith(",9.8"));  // lambda = m g
  const std::string log = read_file(events);
  EXPECT_THAT(log, HasSubstr(",zeno_impacts,zeno_remainder\n"));
  EXPECT_THAT(log, ::testing::ContainsRegex(",zeno:floor,.*,8[0-9],[0-9.e-]+\n"));
  const auto bad = run(elsim + " bouncing_ball --zeno maybe");
  EXPECT_NE(bad.status, 0);
  EXPECT_THAT(bad.output, HasSubstr("--zeno"));
}

TEST(elsim_cli, a_singular_start_stops_with_a_message) {
  // θ = 0 puts the spherical pendulum on its axis, where M = diag(m l², m l² sin²θ) is singular.
  const auto r = run(elsim + " spherical_pendulum --initial theta=0 --output /dev/null");
  EXPECT_EQ(r.status, 3);
  EXPECT_THAT(r.output, HasSubstr("singular"));
}

TEST(elsim_cli, says_its_version) {
  const auto v = run(elsim + " --version");
  EXPECT_EQ(v.status, 0);
  EXPECT_THAT(v.output, HasSubstr("elsim (elgen 0."));
}

TEST(elsim_cli, usage_errors_exit_with_2_and_write_errors_are_not_success) {
  const auto bogus = run(elsim + " bouncing_ball --bogus");
  EXPECT_EQ(bogus.status, 2) << bogus.output;
  const auto wraps = run(elsim + " bouncing_ball --max-events -1");
  EXPECT_EQ(wraps.status, 2);
  EXPECT_THAT(wraps.output, HasSubstr("--max-events must be at least 1"));
  const auto endless = run(elsim + " bouncing_ball --sample-dt 1e-300");
  EXPECT_EQ(endless.status, 2);
  EXPECT_THAT(endless.output, HasSubstr("would write more than 10^8 rows"));
  const std::string same = temp_path("same.csv");
  const auto clash = run(elsim + " bouncing_ball --output " + same + " --events " + same);
  EXPECT_EQ(clash.status, 2);
  EXPECT_THAT(clash.output, HasSubstr("name the same file"));
  const auto full = run(elsim + " bouncing_ball --output /dev/full");
  EXPECT_EQ(full.status, 1);
  EXPECT_THAT(full.output, HasSubstr("writing '/dev/full' failed"));
  // An option's value never swallows the model's name.
  const auto first = run(elsim + " --param m=2 --initial z=2 bouncing_ball --t-end 1 --output /dev/null");
  EXPECT_EQ(first.status, 0) << first.output;
  EXPECT_THAT(first.output, HasSubstr("energy 39.2 ->"));  // m g z = 2 * 9.8 * 2
}

TEST(elgen_cli, help_suggestions_and_usage_errors) {
  const auto help = run(elgen + " help");
  EXPECT_EQ(help.status, 0);
  for (const char* sub : {"derive", "generate", "check", "worksheet"}) EXPECT_THAT(help.output, HasSubstr(sub));
  const auto typo = run(elgen + " deriv " + models + "/simple_pendulum.toml");
  EXPECT_EQ(typo.status, 2);
  EXPECT_THAT(typo.output, HasSubstr("unknown subcommand 'deriv'; did you mean 'derive'?"));
  EXPECT_EQ(run(elgen + " derive").status, 2);  // no model: a usage error
  const auto dash = run(elgen + " generate " + models + "/simple_pendulum.toml --output-dir -");
  EXPECT_EQ(dash.status, 2);
  EXPECT_THAT(dash.output, HasSubstr("--output-dir - is not a directory"));
  const auto nothing = run(elgen + " check " + models + "/simple_pendulum.toml");
  EXPECT_EQ(nothing.status, 0);
  EXPECT_THAT(nothing.output, HasSubstr("has no [[expect]] entries: nothing to check"));
}

// `-` reads the model file from standard input: the same derivation and header as the file,
// and a name that need not equal a stem.
TEST(elgen_cli, a_model_on_standard_input_derives_and_generates_as_the_file) {
  const std::string file = models + "/simple_pendulum.toml";
  const auto piped = run("cat " + file + " | " + elgen + " derive -");
  const auto direct = run(elgen + " derive " + file);
  ASSERT_EQ(piped.status, 0) << piped.output;
  EXPECT_EQ(piped.output, direct.output);
  const std::string a = temp_path("stdin_header"), b = temp_path("file_header");
  ASSERT_EQ(run("cat " + file + " | " + elgen + " generate - --output-dir " + a).status, 0);
  ASSERT_EQ(run(elgen + " generate " + file + " --output-dir " + b).status, 0);
  EXPECT_EQ(read_file(a + "/simple_pendulum.hpp"), read_file(b + "/simple_pendulum.hpp"));
  const auto renamed = run("sed 's/name = \"simple_pendulum\"/name = \"any_name\"/' " + file + " | " + elgen +
                           " generate - --output-dir " + a);
  EXPECT_EQ(renamed.status, 0) << renamed.output;
  EXPECT_TRUE(std::ifstream(a + "/any_name.hpp").good());
  const auto broken = run("printf 'name = \"x\"\\n[coordinates]\\nq = 0\\n' | " + elgen + " check -");
  EXPECT_EQ(broken.status, 1);
  EXPECT_THAT(broken.output, HasSubstr("<stdin>:1: [lagrangian]: missing Lagrangian"));
  const auto sheet = run("cat " + file + " | " + elgen + " worksheet - --output-dir " + a);
  EXPECT_EQ(sheet.status, 2);
  EXPECT_THAT(sheet.output, HasSubstr("the model must be a file"));
}

// Options and models misspelt get the nearest name; --t-start restarts a run at a time.
TEST(elsim_cli, suggestions_and_a_start_time) {
  const auto option = run(elsim + " simple_pendulum --t-ned 3");
  EXPECT_EQ(option.status, 2);
  EXPECT_THAT(option.output, HasSubstr("--t-ned: unknown option; did you mean '--t-end'?"));
  const auto model = run(elsim + " simple_pendlum");
  EXPECT_EQ(model.status, 2);
  EXPECT_THAT(model.output, HasSubstr("unknown model 'simple_pendlum'; did you mean 'simple_pendulum'?"));
  const auto param = run(elsim + " simple_pendulum --param gg=1");
  EXPECT_THAT(param.output, HasSubstr("'gg' is not a parameter of model 'simple_pendulum'; did you mean 'g'?"));
  // The damped driven pendulum has explicit time: a run from t = 0 to 2 and a restart at
  // t = 1 from the row there end in the same state (to the integration's tolerance).
  const std::string full = temp_path("full.csv"), restart = temp_path("restart.csv");
  ASSERT_EQ(run(elsim + " damped_driven_pendulum --t-end 2 --sample-dt 0.5 --rtol 1e-12 --atol 1e-12 --output " + full)
                .status,
            0);
  std::istringstream rows(read_file(full));
  std::string header, line, at_one, last;
  std::getline(rows, header);
  while (std::getline(rows, line)) {
    if (line.rfind("1,", 0) == 0) at_one = line;
    last = line;
  }
  ASSERT_FALSE(at_one.empty()) << read_file(full);
  std::vector<std::string> cells;
  std::stringstream cut(at_one);
  for (std::string c; std::getline(cut, c, ',');) cells.push_back(c);
  ASSERT_EQ(
      run(elsim +
          " damped_driven_pendulum --t-start 1 --t-end 2 --sample-dt 0.5 --rtol 1e-12 --atol 1e-12 --initial theta=" +
          cells[1] + " --initial theta_dot=" + cells[2] + " --output " + restart)
          .status,
      0);
  std::istringstream again(read_file(restart));
  std::string restart_last;
  while (std::getline(again, line)) restart_last = line;
  const auto value = [](const std::string& row, int k) {
    std::stringstream s(row);
    std::string c;
    for (int i = 0; i <= k; ++i) std::getline(s, c, ',');
    return std::stod(c);
  };
  EXPECT_EQ(value(restart_last, 0), 2.0);
  EXPECT_NEAR(value(restart_last, 1), value(last, 1), 1e-9);
  EXPECT_NEAR(value(restart_last, 2), value(last, 2), 1e-9);
  // Without the start time the restart is another motion (the forcing's phase differs).
  const auto shifted = run(elsim + " damped_driven_pendulum --t-end 1 --sample-dt 0.5 --initial theta=" + cells[1] +
                           " --initial theta_dot=" + cells[2]);
  EXPECT_GT(std::fabs(value(shifted.output.substr(shifted.output.rfind("\n1,") + 1), 1) - value(last, 1)), 1e-6);
}

// Numbers are written in the shortest form that reads back exactly: the sample times of
// 0.01 steps read 0.01, 0.02, ..., not 0.010000000000000000208.
TEST(elsim_cli, csv_numbers_are_the_shortest_that_read_back_exactly) {
  const auto r = run(elsim + " simple_pendulum --t-end 0.05 --sample-dt 0.01");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("\n0.01,"));
  EXPECT_THAT(r.output, HasSubstr("\n0.03,"));
  std::istringstream rows(r.output);
  std::string line;
  std::getline(rows, line);
  std::getline(rows, line);
  std::stringstream cells(line);
  for (std::string c; std::getline(cells, c, ',');) {
    const double v = std::stod(c);
    char shortest[40];
    std::snprintf(shortest, sizeof shortest, "%.17g", v);
    EXPECT_EQ(std::stod(shortest), v);
    EXPECT_LE(c.size(), std::string(shortest).size()) << c;
  }
}

// The progress line is for terminals only: a run of a few seconds into a pipe has none.
TEST(elsim_cli, no_progress_line_into_a_pipe) {
  const auto r = run(elsim + " furze_pivot --t-end 30000 --output /dev/null");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

// The energy printed is the Jacobi integral; derive says when it is not conserved and why.
TEST(elgen_cli, derive_says_whether_the_energy_is_conserved) {
  const auto forced = run(elgen + " derive " + models + "/damped_driven_pendulum.toml");
  EXPECT_THAT(forced.output, HasSubstr("not conserved: generalized forces act, dissipation\n"));
  const auto free_pendulum = run(elgen + " derive " + models + "/simple_pendulum.toml");
  EXPECT_THAT(free_pendulum.output, HasSubstr("energy (the Jacobi integral sum q_dot dL/dq_dot - L):"));
  EXPECT_THAT(free_pendulum.output, HasSubstr("conserved between events\n"));
  EXPECT_THAT(free_pendulum.output, HasSubstr("momenta (dL/dq_dot with the controls at rest, u_dot = 0"));
  const auto json = run(elgen + " derive " + models + "/damped_driven_pendulum.toml --format json");
  EXPECT_THAT(
      json.output,
      HasSubstr(
          "\"energy_conserved\": false,\n  \"energy_changes_because\": [\"generalized forces act\", \"dissipation\"]"));
  // Explicit time in L: a pendulum whose length is driven.
  const std::string file = temp_path("driven_length.toml");
  std::ofstream(file) << "name = \"driven_length\"\n[parameters]\ng = 9.8\n[coordinates]\ntheta = 0.5\n"
                         "[lagrangian]\nL = \"1/2*(1 + t/10)^2*theta_dot^2 + g*(1 + t/10)*cos(theta)\"\n";
  EXPECT_THAT(run(elgen + " derive " + file).output, HasSubstr("not conserved: L depends on t explicitly\n"));
}

// elgen's options misspelt after a subcommand get the nearest option of that subcommand.
TEST(elgen_cli, unknown_options_get_the_nearest_option_of_the_subcommand) {
  const auto r = run(elgen + " derive " + models + "/simple_pendulum.toml --fromat json");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("elgen derive: --fromat: unknown option; did you mean '--format'?"));
  const auto g = run(elgen + " generate " + models + "/simple_pendulum.toml --output-dri x");
  EXPECT_EQ(g.status, 2);
  EXPECT_THAT(g.output, HasSubstr("--output-dri: unknown option; did you mean '--output-dir'?"));
  const auto far = run(elgen + " check " + models + "/simple_pendulum.toml --zzzzzz");
  EXPECT_EQ(far.status, 2);
  EXPECT_THAT(far.output, HasSubstr("--zzzzzz: unknown option"));
  EXPECT_THAT(far.output, ::testing::Not(HasSubstr("did you mean")));
}

// A Poincare section: one row per firing of the event, at the event time, with the state after
// it. The bouncing ball's impacts are known in closed form: t1 = sqrt(2 h/g), v_k = e^k sqrt(2 g h)
// after the k-th impact, t_{k+1} = t_k + 2 v_k/g.
TEST(elsim_cli, poincare_sections_write_the_state_after_each_firing) {
  const std::string section = temp_path("section.csv"), events = temp_path("section_events.csv");
  const auto r = run(elsim + " bouncing_ball --t-end 2.5 --poincare floor --output " + section + " --events " + events);
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream lines(read_file(section));
  std::string header;
  std::getline(lines, header);
  EXPECT_EQ(header, "time,z,z_dot,energy,contact_force");
  const double g = 9.8, e = 0.8, h = 1.0;
  double t = std::sqrt(2 * h / g), v = e * std::sqrt(2 * g * h);
  std::size_t rows = 0;
  for (std::string line; std::getline(lines, line); ++rows) {
    double tr = 0, z = 0, zd = 0, energy = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &tr, &z, &zd, &energy), 4) << line;
    EXPECT_NEAR(tr, t, 1e-9) << "impact " << rows + 1;
    EXPECT_NEAR(z, 0.0, 1e-12);
    EXPECT_NEAR(zd, v, 1e-8) << "impact " << rows + 1;
    EXPECT_NEAR(energy, 0.5 * v * v, 1e-7);
    EXPECT_THAT(line, ::testing::EndsWith(",nan")) << "the contact force is not defined at the section";
    t += 2 * v / g;
    v *= e;
  }
  EXPECT_EQ(rows, 4u);  // impacts at 0.45, 1.18, 1.76, 2.22 before t = 2.5
  // As many rows as the event log has firings of the event.
  std::istringstream log(read_file(events));
  std::size_t firings = 0;
  for (std::string line; std::getline(log, line);) firings += line.find(",floor,") != std::string::npos;
  EXPECT_EQ(firings, rows);
  // The summary's energies are those of the run's start and end, as without the section (also
  // when the event never fires: furze_pivot's upper buffer within 20 s).
  const auto energies = [](const std::string& out) { return out.substr(out.rfind("energy ")); };
  const auto plain = run(elsim + " bouncing_ball --t-end 2.5 --output /dev/null");
  EXPECT_EQ(energies(r.output), energies(plain.output));
  const auto none = run(elsim + " furze_pivot --t-end 20 --poincare upper_buffer --output " + section);
  ASSERT_EQ(none.status, 0) << none.output;
  EXPECT_THAT(none.output, HasSubstr(" 0 rows"));
  EXPECT_EQ(energies(none.output), energies(run(elsim + " furze_pivot --t-end 20 --output /dev/null").output));
  // An event the model does not have is a usage error with the nearest name.
  const auto bad = run(elsim + " bouncing_ball --poincare flor --output " + section);
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("has no event 'flor'"));
  EXPECT_THAT(bad.output, HasSubstr("did you mean 'floor'?"));
}

namespace {

// The numbers after "key": in a JSON text (a flat reading, enough for elsim's answers).
// A CSV file's cells as text (no quoting: elsim writes none), its header apart.
std::vector<std::vector<std::string>> csv_rows(const std::string& path, std::vector<std::string>& header) {
  std::istringstream in(read_file(path));
  std::vector<std::vector<std::string>> rows;
  auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::string cell;
    std::istringstream l(line);
    while (std::getline(l, cell, ',')) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
  };
  std::string line;
  header.clear();
  if (std::getline(in, line)) header = cells(line);
  while (std::getline(in, line)) rows.push_back(cells(line));
  return rows;
}

std::vector<double> json_numbers(const std::string& json, const std::string& key) {
  std::vector<double> out;
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return out;
  std::size_t i = at + key.size() + 4;
  int depth = 0;
  do {
    if (json[i] == '[' || json[i] == '{')
      ++depth;
    else if (json[i] == ']' || json[i] == '}')
      --depth;
    else if (std::isdigit(static_cast<unsigned char>(json[i])) || json[i] == '-') {
      std::size_t used = 0;
      out.push_back(std::stod(json.substr(i), &used));
      i += used;
      if (depth == 0) break;
      continue;
    }
    ++i;
  } while (depth > 0 && i < json.size());
  return out;
}

}  // namespace

// The ball on a vibrating table (a model file outside models/): the period-1 orbit's phase and
// velocity, and multipliers whose product is e^2 (the closed forms are in tangent_test).
TEST(elsim_cli, periodic_orbit_of_the_table_ball_as_json) {
  const double g = 9.8, w = 10.0, e = 0.5, A = 0.12, T = 2 * M_PI / w;  // A_min = 0.1026
  const double V = g * T * (1 - e) / (2 * (1 + e)), c = V / (A * w);
  const double t_star = std::atan2(std::sqrt(1 - c * c), c) / w, v_plus = g * T / 2;
  std::ostringstream command;
  command.precision(17);
  // The shipped vibrating table (the same ball and table as tests/models/table_ball.toml), built in:
  // nothing is compiled (a branch of a model file by path is tested from Python, test_branches).
  command << elsim << " vibrating_table --periodic-orbit table --period " << T << " --param A=" << A
          << " --param w=" << w << " --param e=" << e << " --t-start " << t_star + 0.002
          << " --initial y=" << A * std::sin(w * (t_star + 0.002)) << " --initial y_dot=" << v_plus * 1.01
          << " --t-end 100 --rtol 1e-13 --atol 1e-13";
  const auto r = run(command.str() + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  // The converged orbit's JSON on a full disk: not a success.
  const auto full = run("{ " + command.str() + " > /dev/full; }");
  EXPECT_EQ(full.status, 1) << full.output;
  EXPECT_THAT(full.output, HasSubstr("elsim: writing standard output failed"));
  EXPECT_THAT(r.output, HasSubstr("\"event\": \"table\", \"returns\": 1"));
  EXPECT_THAT(r.output, HasSubstr("\"stable\": true"));
  EXPECT_THAT(r.output, HasSubstr("\"eigenvectors\": [{\"y\": ["));
  EXPECT_THAT(r.output, HasSubstr(", \"t\": ["));
  const auto period = json_numbers(r.output, "period"), t = json_numbers(r.output, "t_section"),
             state = json_numbers(r.output, "state"), multipliers = json_numbers(r.output, "multipliers");
  ASSERT_EQ(period.size(), 1u);
  EXPECT_NEAR(period[0], T, 1e-12);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_NEAR(std::remainder(t[0] - t_star, T), 0.0, 1e-8);
  ASSERT_EQ(state.size(), 2u);
  EXPECT_NEAR(state[1], v_plus, 1e-8);
  ASSERT_EQ(multipliers.size(), 4u) << r.output;  // two [re, im] pairs
  const std::complex<double> m1(multipliers[0], multipliers[1]), m2(multipliers[2], multipliers[3]);
  EXPECT_NEAR(std::abs(m1 * m2), e * e, 1e-8);
  // A model with explicit time needs the period; no convergence is exit status 3 with a reason.
  const auto no_period = run(elsim + " " + ELGEN_TEST_DIR + "/models/table_ball.toml --periodic-orbit table 2>&1");
  EXPECT_EQ(no_period.status, 2);
  EXPECT_THAT(no_period.output, HasSubstr("--period"));
  const auto none = run(elsim + " bouncing_ball --periodic-orbit floor --t-end 3 2>&1");
  EXPECT_EQ(none.status, 3) << none.output;
  EXPECT_THAT(none.output, HasSubstr("no periodic orbit through 'floor' found"));
  const auto typo = run(elsim + " bouncing_ball --periodic-orbit flor 2>&1");
  EXPECT_EQ(typo.status, 2);
  EXPECT_THAT(typo.output, HasSubstr("did you mean 'floor'?"));
  EXPECT_EQ(run(elsim + " bouncing_ball --periodic-orbit floor --period 2 2>&1").status, 2);
  EXPECT_EQ(run(elsim + " bouncing_ball --returns 2 2>&1").status, 2);
}

// Without --initial the orbit starts from a plain run's settled section point: the damped driven
// pendulum's stroboscopic orbit, the same as from a start near it; K chosen by the period (2 T:
// two returns), the elastic bouncing ball's neutral orbit; too few section points say what to try.
TEST(elsim_cli, periodic_orbit_seeded_from_a_plain_run) {
  const std::string model = std::string(ELGEN_TEST_DIR) + "/models/strobed_pendulum.toml";
  const std::string T = " --period 3.141592653589793", options = " --t-end 60 --rtol 1e-12 --atol 1e-12";
  const auto seeded = run(elsim + " " + model + " --periodic-orbit strobe" + T + options + " 2>&1");
  ASSERT_EQ(seeded.status, 0) << seeded.output;
  EXPECT_THAT(seeded.output, HasSubstr("starting from the plain run's section point at t = "));
  EXPECT_THAT(seeded.output, HasSubstr("\"seed\": {\"t\": "));
  EXPECT_THAT(seeded.output, HasSubstr("\"returns\": 1"));
  const auto given = run(elsim + " " + model + " --periodic-orbit strobe" + T + options + " --initial theta=0.3 2>&1");
  ASSERT_EQ(given.status, 0) << given.output;
  EXPECT_THAT(given.output, testing::Not(HasSubstr("seed")));
  const auto a = json_numbers(seeded.output, "state"), b = json_numbers(given.output, "state");
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(a[i], b[i], 1e-9);
  const auto twice =
      run(elsim + " " + model + " --periodic-orbit strobe --period 6.283185307179586" + options + " 2>&1");
  ASSERT_EQ(twice.status, 0) << twice.output;
  EXPECT_THAT(twice.output, HasSubstr("(2 returns apart by"));
  const auto c = json_numbers(twice.output, "state");
  ASSERT_EQ(c.size(), 2u);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(c[i], b[i], 1e-9);
  const auto elastic = run(elsim + " bouncing_ball --param e=1 --periodic-orbit floor 2>&1");
  ASSERT_EQ(elastic.status, 0) << elastic.output;
  EXPECT_THAT(elastic.output, HasSubstr("\"stability\": \"neutral\""));
  const auto few = run(elsim + " bouncing_ball --periodic-orbit floor --t-end 0.5 2>&1");
  EXPECT_EQ(few.status, 3) << few.output;
  EXPECT_THAT(few.output, HasSubstr("passed the section 1 time up to t = 0.5"));
  EXPECT_THAT(few.output, HasSubstr("try --returns K"));
  EXPECT_THAT(few.output, HasSubstr("--initial"));
}

// A forcing frequency continued (--period-scales inverse: T = 2 pi / w follows w): the vibrating
// table's period-1 orbits in w, each on the closed form (take-off at g T / 2, the phase from
// A w cos(w t*) = g T (1 - e) / (2 (1 + e))) with T = 2 pi / w, and the period doubling where
// A w^2 reaches its closed-form value; a sweep of orbits in w with the same scaling gives the same
// orbits, and without it a point that returns once is not taken for an orbit; the usage errors.
TEST(elsim_cli, a_branch_in_the_forcing_frequency_has_its_period_follow_it) {
  const double g = 9.8, A = 0.12, e = 0.5;
  const double w_pd =
      std::sqrt(std::hypot(2 * g * (1 + e * e) / ((1 + e) * (1 + e)), M_PI * g * (1 - e) / (1 + e)) / A);
  const std::string base = elsim + " vibrating_table --periodic-orbit table --period 0.6283185307179586 --t-end 40 ";
  const auto check_rows = [&](const std::string& file, std::size_t& rows) {
    std::istringstream lines(read_file(file));
    std::string line;
    std::getline(lines, line);
    ASSERT_EQ(line.rfind("w,period,returns,t_section,y,y_dot,", 0), 0u) << line;
    while (std::getline(lines, line)) {
      double w = 0, period = 0, returns = 0, t = 0, y = 0, yd = 0;
      ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &w, &period, &returns, &t, &y, &yd), 6) << line;
      const double T = 2 * M_PI / w, V = g * T * (1 - e) / (2 * (1 + e));
      EXPECT_NEAR(period, T, 1e-14) << line;
      EXPECT_NEAR(yd, g * T / 2, 1e-7) << line;
      EXPECT_NEAR(std::remainder(w * t - std::acos(V / (A * w)), 2 * M_PI), 0.0, 1e-7) << line;
      ++rows;
    }
  };
  const std::string branch = temp_path("w_branch.csv");
  const auto r = run(base + "--period-scales inverse --continue w=10:11.5 --output " + branch + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto pd = json_numbers(r.output, "w");
  ASSERT_EQ(pd.size(), 1u) << r.output;
  EXPECT_NEAR(pd[0], w_pd, 1e-7 * w_pd);
  std::size_t rows = 0;
  check_rows(branch, rows);
  EXPECT_GE(rows, 10u);
  const std::string swept = temp_path("w_sweep.csv");
  const auto s = run(base + "--period-scales inverse --sweep w=10:11:6 --output " + swept + " 2>&1");
  ASSERT_EQ(s.status, 0) << s.output;
  rows = 0;
  check_rows(swept, rows);
  EXPECT_EQ(rows, 6u);
  // Without the scaling the period stays 2 pi / 10: at w = 10.5 a point returns after it once (a
  // fixed point of that map) but the motion does not repeat; no orbit, and the reason.
  const auto fixed = run(base + "--sweep w=10:10.5:2 --output " + swept + " 2>&1");
  EXPECT_EQ(fixed.status, 3) << fixed.output;
  EXPECT_THAT(fixed.output, HasSubstr("T is not a period of the model's forcing"));
  EXPECT_THAT(read_file(swept), HasSubstr("not_found"));
  const std::pair<std::string, std::string> wrong[] = {
      {"--period-scales inverse --output " + swept, "--period-scales goes with --periodic-orbit and --continue"},
      {"--period-scales inverse --continue w=-1:1 --output " + swept, "whose range must not reach 0"},
      {"--period-scales twice --continue w=10:11 --output " + swept, "--period-scales"},
  };
  for (const auto& [options, message] : wrong) {
    const auto bad = run(base + options + " 2>&1");
    EXPECT_EQ(bad.status, 2) << options << ": " << bad.output;
    EXPECT_THAT(bad.output, HasSubstr(message)) << options;
  }
  const auto autonomous =
      run(elsim + " bouncing_ball --periodic-orbit floor --period-scales inverse --continue e=0.5:0.9 --output " +
          swept + " 2>&1");
  EXPECT_EQ(autonomous.status, 2);
  EXPECT_THAT(autonomous.output, HasSubstr("does not depend on time"));
}

// --continue names a parameter or a control; anything else is refused with both lists (the
// branch in a control itself: continuation_test).
TEST(elsim_cli, continue_takes_a_parameter_or_a_control) {
  const auto r =
      run(elsim + " seated_swing --periodic-orbit sit_up --continue k=0:1 --output " + temp_path("k.csv") + " 2>&1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("'k' is not a parameter or a control of model 'seated_swing'"));
  EXPECT_THAT(r.output, HasSubstr("(a control)"));
}

// A model with explicit time: the orbits' accuracy does not depend on when they are found. The
// branch from a seed at t = 244 (a plain run to t = 400) is on the closed form to Newton's
// tolerance (1e-8 of the state's size, 3.08, over |1 - mu| >= 1/2), as one found near t = 0 is:
// the residual was once scaled by the time as well, and the points were 100 times less accurate.
TEST(elsim_cli, a_branch_found_late_in_time_is_as_accurate_as_one_found_early) {
  const double g = 9.8, w = 10.0, e = 0.5, T = 2 * M_PI / w, V = g * T * (1 - e) / (2 * (1 + e));
  const std::string csv = temp_path("late_branch.csv");
  std::ostringstream command;
  command.precision(17);
  command << elsim << " vibrating_table --periodic-orbit table --period " << T
          << " --continue A=0.12:0.149 --t-end 400 --output " << csv << " 2>&1";
  const auto r = run(command.str());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("starting from the plain run's section point at t = 2"));
  std::istringstream lines(read_file(csv));
  std::string line;
  std::getline(lines, line);
  std::size_t rows = 0;
  while (std::getline(lines, line)) {
    double A = 0, period = 0, returns = 0, t = 0, y = 0, yd = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &A, &period, &returns, &t, &y, &yd), 6) << line;
    EXPECT_GT(t, 200.0);
    EXPECT_NEAR(yd, g * T / 2, 6e-8) << line;
    EXPECT_NEAR(std::remainder(w * t - std::acos(V / (A * w)), 2 * M_PI), 0.0, 6e-8 * w / g) << line;
    ++rows;
  }
  EXPECT_GE(rows, 10u);
}

// --continue: the table ball's period-1 branch in A as CSV (every row on the closed form
// v+ = g T / 2, the phase from A w cos(w t*) = g T (1 - e) / (2 (1 + e))), the period doubling in
// the JSON at its closed-form amplitude, and the usage errors.
// --slack follow with a section and in a sweep (the built-in standing swing, its twin built in;
// it goes slack at t = 13.7 and is jerked taut again): the section rows are the event log's
// states just after each squat of the same followed run, slack phases included; a sweep's rows are
// the last rows of the same followed runs one by one.
TEST(elsim_cli, slack_follow_gives_sections_and_sweeps_of_the_followed_run) {
  const std::string events = temp_path("followed_events.csv"), section = temp_path("followed_section.csv");
  const std::string base = elsim + " standing_swing --slack follow --t-end 20";
  ASSERT_EQ(run(base + " --output /dev/null --events " + events).status, 0);
  const auto r = run(base + " --poincare squat --output " + section + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  std::vector<std::string> header;
  const auto log = csv_rows(events, header);
  const auto rows = csv_rows(section, header);
  ASSERT_EQ(header,
            (std::vector<std::string>{"time", "theta", "theta_dot", "length", "energy", "tension", "r_length"}));
  std::vector<std::vector<std::string>> squats;
  bool slack_between = false, slack = false;
  for (const auto& e : log) {
    if (e[2] == "slack:tension") slack = true;
    if (e[2] == "taut:tension") slack = false;
    if (e[2] != "squat") continue;
    squats.push_back(e);
    slack_between = slack_between || slack;
  }
  EXPECT_TRUE(slack_between) << "no squat while the rope is slack: the section's slack rows are not tested";
  ASSERT_EQ(rows.size(), squats.size());
  ASSERT_GE(rows.size(), 10u);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k][0], squats[k][1]);                                              // time
    for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(rows[k][1 + i], squats[k][5 + i]);  // the state after
    EXPECT_EQ(rows[k][4], squats[k][4]);                                              // energy after
    EXPECT_EQ(rows[k][6], "nan");
  }
  // The sweep: each run's last row, as the same run alone ends.
  const std::string swept = temp_path("followed_sweep.csv");
  ASSERT_EQ(run(base + " --sweep theta=0.3:0.34:3 --threads 2 --output " + swept).status, 0);
  const auto grid = csv_rows(swept, header);
  ASSERT_EQ(header.front(), "theta");
  ASSERT_EQ(grid.size(), 3u);
  for (const auto& g : grid) {
    const std::string alone = temp_path("followed_alone.csv");
    ASSERT_EQ(run(base + " --initial theta=" + g[0] + " --sample-dt 20 --output " + alone).status, 0);
    std::vector<std::string> h;
    const auto own = csv_rows(alone, h);
    ASSERT_FALSE(own.empty());
    const std::vector<std::string> expected(own.back().begin(), own.back().end());
    EXPECT_EQ(std::vector<std::string>(g.begin() + 1, g.begin() + 1 + static_cast<std::ptrdiff_t>(expected.size())),
              expected);
    EXPECT_EQ(g[g.size() - 2], "completed");
  }
}

TEST(elsim_cli, continue_writes_the_table_balls_branch_and_its_period_doubling) {
  const double g = 9.8, w = 10.0, e = 0.5, T = 2 * M_PI / w, V = g * T * (1 - e) / (2 * (1 + e));
  const double A_min = V / w,
               A_pd = std::hypot(2 * g * (1 + e * e) / ((1 + e) * (1 + e)), M_PI * g * (1 - e) / (1 + e)) / (w * w);
  const double A0 = 1.1 * A_min, t0 = std::acos(V / (A0 * w)) / w + 0.002;
  const std::string csv = temp_path("branch.csv");
  std::ostringstream command;
  command.precision(17);
  // The shipped vibrating table (the same ball and table as tests/models/table_ball.toml), built in:
  // nothing is compiled (a branch of a model file by path is tested from Python, test_branches).
  command << elsim << " vibrating_table --periodic-orbit table --period " << T << " --param w=" << w
          << " --param e=" << e << " --t-start " << t0 << " --initial y=" << A0 * std::sin(w * t0)
          << " --initial y_dot=" << g * T / 2 * 1.01 << " --rtol 1e-12 --atol 1e-12";
  const std::string base = command.str();
  std::ostringstream range;
  range.precision(17);
  range << " --continue A=" << A0 << ":" << 2 * A_min;
  const auto r = run(base + range.str() + " --output " + csv + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("\"parameter\": \"A\""));
  EXPECT_THAT(r.output, HasSubstr("\"reached\": true"));
  EXPECT_THAT(r.output, HasSubstr("\"label\": \"period_doubling\""));
  const auto pd = json_numbers(r.output, "A");
  ASSERT_EQ(pd.size(), 1u) << r.output;
  EXPECT_NEAR(pd[0] / A_pd, 1.0, 1e-7);
  std::istringstream lines(read_file(csv));
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "A,period,returns,t_section,y,y_dot,mu1_re,mu1_im,mu2_re,mu2_im,stable,stability,label");
  std::size_t rows = 0, doublings = 0;
  std::string last;
  while (std::getline(lines, line)) {
    double A = 0, period = 0, returns = 0, t = 0, y = 0, yd = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &A, &period, &returns, &t, &y, &yd), 6) << line;
    EXPECT_EQ(returns, 1.0);
    EXPECT_NEAR(period, T, 1e-15);
    EXPECT_NEAR(yd, g * T / 2, 1e-7) << line;
    EXPECT_NEAR(std::remainder(w * t - std::acos(V / (A * w)), 2 * M_PI), 0.0, 1e-7) << line;
    EXPECT_NEAR(y, A * std::sin(w * t), 1e-9) << line;
    const bool stable = line.find(",1,stable,") != std::string::npos;
    if (line.find("period_doubling") == std::string::npos) {
      EXPECT_EQ(stable, A < A_pd) << line;
    }
    doublings += line.find(",period_doubling") != std::string::npos;
    ++rows;
    last = line;
  }
  EXPECT_GE(rows, 10u);
  EXPECT_EQ(doublings, 1u);
  EXPECT_THAT(last, testing::EndsWith(",end"));
  // Usage errors (exit status 2) name what is wrong.
  const std::pair<std::string, std::string> wrong[] = {
      {range.str(), "--output FILE"},
      {" --continue B=0.1:0.2 --output " + csv, "'B' is not a parameter"},
      {" --continue A=0.1:0.1 --output " + csv, "range is empty"},
      {" --continue A=0.1 --output " + csv, "NAME=FROM:TO"},
      {" --continue A=0.1:x --output " + csv, "finite numbers"},
      {range.str() + " --step 2 --output " + csv, "--step"},
  };
  for (const auto& [options, message] : wrong) {
    const auto bad = run(base + options + " 2>&1");
    EXPECT_EQ(bad.status, 2) << options << ": " << bad.output;
    EXPECT_THAT(bad.output, HasSubstr(message)) << options;
  }
  // --switch: past the period doubling the rows are the doubled branch's (2 returns, period 2 T).
  const auto switched = run(base + range.str() + " --switch --output " + csv + " 2>&1");
  ASSERT_EQ(switched.status, 0) << switched.output;
  EXPECT_THAT(switched.output, HasSubstr("\"switched\": true"));
  std::istringstream doubled(read_file(csv));
  std::getline(doubled, line);
  bool past = false;
  std::size_t rows2 = 0;
  while (std::getline(doubled, line)) {
    double A = 0, period = 0, returns = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &A, &period, &returns), 3) << line;
    EXPECT_EQ(returns, past ? 2.0 : 1.0) << line;
    EXPECT_NEAR(period, past ? 2 * T : T, 1e-15) << line;
    rows2 += past;
    past = past || line.find(",period_doubling") != std::string::npos;
  }
  EXPECT_GE(rows2, 5u);
  EXPECT_EQ(run(base + " --switch 2>&1").status, 2);
  // --sweep with --periodic-orbit: an orbit per value, each from the last, on the same closed
  // form as the branch, and at TO the branch's end point.
  std::ostringstream sweep;
  sweep.precision(17);
  sweep << " --sweep A=" << A0 << ":" << 2 * A_min << ":7";
  const auto swept = run(base + sweep.str() + " --output " + csv + " 2>&1");
  ASSERT_EQ(swept.status, 0) << swept.output;
  EXPECT_THAT(swept.output, HasSubstr("\"count\": 7, \"found\": 7"));
  std::istringstream rows_of_sweep(read_file(csv));
  std::getline(rows_of_sweep, line);
  EXPECT_EQ(line, "A,period,returns,t_section,y,y_dot,mu1_re,mu1_im,mu2_re,mu2_im,stable,stability,label");
  std::size_t swept_rows = 0;
  while (std::getline(rows_of_sweep, line)) {
    double A = 0, period = 0, returns = 0, t = 0, y = 0, yd = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &A, &period, &returns, &t, &y, &yd), 6) << line;
    EXPECT_NEAR(A, A0 + (2 * A_min - A0) * static_cast<double>(swept_rows) / 6, 1e-15);
    EXPECT_NEAR(yd, g * T / 2, 1e-7) << line;
    EXPECT_NEAR(std::remainder(w * t - std::acos(V / (A * w)), 2 * M_PI), 0.0, 1e-7) << line;
    EXPECT_EQ(line.find(",1,stable,") != std::string::npos, A < A_pd) << line;
    ++swept_rows;
  }
  EXPECT_EQ(swept_rows, 7u);
  for (const std::string& wrong_sweep : {sweep.str() + sweep.str(), std::string(" --sweep y=0.1:0.2:3"),
                                         sweep.str() + range.str(), sweep.str() + " --threads 2"})
    EXPECT_EQ(run(base + wrong_sweep + " --output " + csv + " 2>&1").status, 2) << wrong_sweep;
  EXPECT_EQ(run(base + sweep.str() + " 2>&1").status, 2);
  EXPECT_EQ(run(elsim + " bouncing_ball --continue e=0.5:0.6 2>&1").status, 2);
  EXPECT_EQ(run(elsim + " bouncing_ball --step 0.1 2>&1").status, 2);
  // Below the fold there is no orbit to start from: exit status 3 with the reason.
  const auto none =
      run(base + " --param A=" + std::to_string(0.5 * A_min) + " --continue A=" + std::to_string(0.5 * A_min) + ":" +
          std::to_string(0.9 * A_min) + " --output " + csv + " 2>&1");
  EXPECT_EQ(none.status, 3) << none.output;
  EXPECT_THAT(none.output, HasSubstr("no branch"));
}

// --sensitivity: the state transition matrix of the bouncing ball through one impact in closed
// form (flight [[1, t], [0, 1]], impact [[-e, 0], [-(1 + e) g / v, -e]]); NaN where impacts
// accumulate, with exit status 3.
TEST(elsim_cli, sensitivity_columns_are_the_state_transition_matrix) {
  const std::string out = temp_path("sensitivity.csv");
  const auto r =
      run(elsim + " bouncing_ball --t-end 0.6 --sensitivity --rtol 1e-12 --atol 1e-12 --output " + out + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream lines(read_file(out));
  std::string header, line, last;
  std::getline(lines, header);
  EXPECT_EQ(header, "time,z,z_dot,energy,contact_force,phi:z:z,phi:z:z_dot,phi:z_dot:z,phi:z_dot:z_dot");
  while (std::getline(lines, line)) last = line;
  double t = 0, z = 0, zd = 0, energy = 0, force = 0, p[4] = {};
  ASSERT_EQ(std::sscanf(last.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &z, &zd, &energy, &force, &p[0], &p[1],
                        &p[2], &p[3]),
            9)
      << last;
  const double g = 9.8, e = 0.8, t_hit = std::sqrt(2 / g), v = -g * t_hit;
  using m2 = std::array<double, 4>;  // row-major 2 x 2
  const auto times = [](const m2& a, const m2& b) {
    return m2{a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3], a[2] * b[0] + a[3] * b[2],
              a[2] * b[1] + a[3] * b[3]};
  };
  const m2 flight1{1, t_hit, 0, 1}, flight2{1, t - t_hit, 0, 1}, jump{-e, 0, -(1 + e) * g / v, -e};
  const m2 expected = times(flight2, times(jump, flight1));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(p[i], expected[static_cast<std::size_t>(i)], 1e-8) << "phi entry " << i;
  const auto zeno = run(elsim + " bouncing_ball --t-end 6 --sensitivity --output " + out + " 2>&1");
  EXPECT_EQ(zeno.status, 3);
  EXPECT_THAT(zeno.output, HasSubstr("the phi columns are NaN from there on"));
  EXPECT_THAT(read_file(out), HasSubstr(",nan,nan,nan,nan"));
}

namespace {

// The last row of a CSV as numbers, and its header (the report lines elsim writes on standard
// error, which run() merges, left out: a row starts with its time).
std::vector<double> last_row(const std::string& csv, std::string& header) {
  std::istringstream lines(csv);
  std::string line, last;
  std::getline(lines, header);
  while (std::getline(lines, line))
    if (!line.empty() && (std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-')) last = line;
  std::vector<double> v;
  std::stringstream cells(last);
  for (std::string c; std::getline(cells, c, ',');) v.push_back(c == "nan" ? NAN : std::stod(c));
  return v;
}

// The bouncing ball from rest at height 1 in closed form at time t: (z, z_dot) after its impacts
// (each at the floor, z_dot -> -e z_dot).
std::array<double, 2> bouncing_ball_at(double t, double e, double g) {
  double t0 = 0, z0 = 1, v0 = 0;
  for (;;) {
    const double hit = t0 + (v0 + std::sqrt(v0 * v0 + 2 * g * z0)) / g;  // z0 + v0 s - g s^2 / 2 = 0
    if (hit > t) break;
    v0 = -e * (v0 - g * (hit - t0));
    t0 = hit, z0 = 0;
  }
  const double s = t - t0;
  return {z0 + v0 * s - g * s * s / 2, v0 - g * s};
}

}  // namespace

// --sensitivity-to: the bouncing ball's dz/de, dz/dg (and z_dot's) after one and after two
// impacts against central differences of its closed form, at tolerances from 1e-8 to 1e-12; the
// vibrating table's derivatives in A and w (its guard moves with them) and e against central
// differences of runs at 1e-13; with --sensitivity beside them Phi is unchanged; NaN where
// impacts accumulate (exit status 3); the usage errors.
TEST(elsim_cli, sensitivity_to_parameters_through_impacts) {
  for (const double t : {0.8, 1.4})
    for (const char* tolerance : {"1e-8", "1e-10", "1e-12"}) {
      SCOPED_TRACE(std::string("t = ") + std::to_string(t) + ", rtol " + tolerance);
      const auto r =
          run(elsim + " bouncing_ball --t-end " + std::to_string(t) + " --sensitivity-to e --sensitivity-to g --rtol " +
              tolerance + " --atol " + tolerance + " --output - 2> /dev/null");
      ASSERT_EQ(r.status, 0) << r.output;
      std::string header;
      const auto v = last_row(r.output, header);
      ASSERT_EQ(header, "time,z,z_dot,energy,contact_force,phi:z:e,phi:z:g,phi:z_dot:e,phi:z_dot:g");
      ASSERT_EQ(v.size(), 9u);
      const double e = 0.8, g = 9.8, h = 1e-5, within = 1e3 * std::stod(tolerance) + 1e-8;
      const auto de = [&](int i) {
        return (bouncing_ball_at(t, e + h, g)[i] - bouncing_ball_at(t, e - h, g)[i]) / (2 * h);
      };
      const auto dg = [&](int i) {
        return (bouncing_ball_at(t, e, g + h)[i] - bouncing_ball_at(t, e, g - h)[i]) / (2 * h);
      };
      EXPECT_NEAR(v[5], de(0), within);
      EXPECT_NEAR(v[6], dg(0), within);
      EXPECT_NEAR(v[7], de(1), within);
      EXPECT_NEAR(v[8], dg(1), within);
    }
  // A guard that moves with the parameters (y - A sin(w t)): against central differences of runs.
  const std::string base = elsim + " vibrating_table --t-end 1.5 --output - ";
  std::string header;
  const auto r = run(base + "--sensitivity-to A --sensitivity-to w --sensitivity-to e --rtol 1e-12 --atol 1e-12 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("3 events"));
  const auto v = last_row(r.output, header);
  ASSERT_EQ(header, "time,y,y_dot,energy,contact_force,phi:y:A,phi:y:w,phi:y:e,phi:y_dot:A,phi:y_dot:w,phi:y_dot:e");
  const std::pair<const char*, double> parameters[] = {{"A", 0.12}, {"w", 10.0}, {"e", 0.5}};
  for (std::size_t j = 0; j < 3; ++j) {
    const auto [name, value] = parameters[j];
    const double h = 1e-5 * value;
    std::ostringstream plus, minus;
    plus.precision(17), minus.precision(17);
    plus << base << "--param " << name << "=" << value + h << " --rtol 1e-13 --atol 1e-13 2> /dev/null";
    minus << base << "--param " << name << "=" << value - h << " --rtol 1e-13 --atol 1e-13 2> /dev/null";
    const auto a = last_row(run(plus.str()).output, header), b = last_row(run(minus.str()).output, header);
    for (std::size_t i = 0; i < 2; ++i) {
      const double difference = (a[1 + i] - b[1 + i]) / (2 * h);
      EXPECT_NEAR(v[5 + 3 * i + j], difference, 1e-6 * std::max(1.0, std::abs(difference))) << name << " " << i;
    }
  }
  // Beside --sensitivity: its Phi columns are those of --sensitivity alone.
  const auto both = run(base + "--sensitivity --sensitivity-to A --rtol 1e-12 --atol 1e-12 2> /dev/null");
  const auto alone = run(base + "--sensitivity --rtol 1e-12 --atol 1e-12 2> /dev/null");
  const auto w = last_row(both.output, header);
  EXPECT_EQ(header,
            "time,y,y_dot,energy,contact_force,phi:y:y,phi:y:y_dot,phi:y_dot:y,phi:y_dot:y_dot,phi:y:A,phi:y_dot:A");
  const auto u = last_row(alone.output, header);
  ASSERT_EQ(w.size(), u.size() + 2);
  for (std::size_t i = 0; i < u.size(); ++i) EXPECT_EQ(w[i], u[i]) << i;
  EXPECT_DOUBLE_EQ(w[9], v[5]);
  // Accumulating impacts: not followed, NaN from there, exit status 3.
  const auto zeno = run(elsim + " bouncing_ball --t-end 6 --sensitivity-to e --output - 2>&1");
  EXPECT_EQ(zeno.status, 3);
  EXPECT_THAT(zeno.output, HasSubstr("the run's derivatives are not followed through"));
  EXPECT_THAT(zeno.output, HasSubstr(",nan,nan"));
  const std::pair<std::string, std::string> wrong[] = {
      {" --sensitivity-to k", "--sensitivity-to: 'k' is not a parameter of model 'bouncing_ball'"},
      {" --sensitivity-to e --sensitivity-to e", "--sensitivity-to e is given twice"},
      {" --sensitivity-to e --sweep e=0.5:0.9:3", "--sweep does not combine with --sensitivity"},
  };
  for (const auto& [options, message] : wrong) {
    const auto bad = run(elsim + " bouncing_ball --output /dev/null" + options + " 2>&1");
    EXPECT_EQ(bad.status, 2) << options;
    EXPECT_THAT(bad.output, HasSubstr(message)) << options;
  }
}

// --sweep: every row is the last row of the single run at its grid point (the same bytes), in
// grid order (first --sweep slowest), the same on 1 and 2 threads; with --poincare the rows are
// each run's section points.
TEST(elsim_cli, sweep_rows_are_the_single_runs_bit_for_bit) {
  const std::string two = temp_path("sweep2.csv"), one = temp_path("sweep1.csv"), single = temp_path("single.csv");
  const std::string grid = " furze_pivot_impact --t-end 8 --sweep r=0.5:0.9:3 --sweep theta_star=0.5:0.7:2";
  ASSERT_EQ(run(elsim + grid + " --threads 2 --output " + two + " 2>&1").status, 0);
  ASSERT_EQ(run(elsim + grid + " --threads 1 --output " + one + " 2>&1").status, 0);
  EXPECT_EQ(read_file(two), read_file(one));
  std::istringstream lines(read_file(two));
  std::string header, line;
  std::getline(lines, header);
  EXPECT_EQ(header, "r,theta_star,time,theta1,theta2,theta1_dot,theta2_dot,energy,contact_force,outcome,events");
  std::vector<std::pair<std::string, std::string>> expected_order = {{"0.5", "0.5"}, {"0.5", "0.7"}, {"0.7", "0.5"},
                                                                     {"0.7", "0.7"}, {"0.9", "0.5"}, {"0.9", "0.7"}};
  std::size_t rows = 0;
  while (std::getline(lines, line)) {
    ASSERT_LT(rows, expected_order.size());
    const auto c1 = line.find(','), c2 = line.find(',', c1 + 1);
    const std::string r = line.substr(0, c1), theta_star = line.substr(c1 + 1, c2 - c1 - 1);
    EXPECT_EQ(r, expected_order[rows].first);
    EXPECT_EQ(theta_star, expected_order[rows].second);
    const auto s = run(elsim + " furze_pivot_impact --t-end 8 --param r=" + r + " --param theta_star=" + theta_star +
                       " --output " + single + " 2>&1");
    ASSERT_EQ(s.status, 0) << s.output;
    std::istringstream trajectory(read_file(single));
    std::string last, l;
    while (std::getline(trajectory, l)) last = l;
    const std::string state = line.substr(c2 + 1, line.find(",completed,") - c2 - 1);
    EXPECT_EQ(state, last) << "grid point " << rows;
    const std::size_t events = std::stoul(line.substr(line.rfind(',') + 1));
    EXPECT_THAT(s.output, HasSubstr(std::to_string(events) + " events;"));
    ++rows;
  }
  EXPECT_EQ(rows, 6u);
  // Section rows: as many per run as its single run's section has.
  const auto section = run(elsim + " bouncing_ball --t-end 2.5 --sweep e=0.5:0.8:2 --poincare floor --output " + two);
  ASSERT_EQ(section.status, 0) << section.output;
  std::size_t at_05 = 0, at_08 = 0;
  std::istringstream srows(read_file(two));
  std::getline(srows, header);
  EXPECT_EQ(header, "e,time,z,z_dot,energy,contact_force");
  while (std::getline(srows, line)) (line.rfind("0.5,", 0) == 0 ? at_05 : at_08)++;
  EXPECT_EQ(at_08, 4u);     // the 0.8 ball's impacts before t = 2.5 (see the Poincare test)
  EXPECT_GT(at_05, at_08);  // a smaller e bounces more often
  // Usage errors.
  for (const std::string bad : {" --sweep r=0.5:0.9", " --sweep q=0:1:3", " --sweep r=0:1:0", " --sweep r=0:1:2.5",
                                " --sweep r=0:1:2 --sweep r=0:1:2", " --threads 2", " --sweep r=0:1:2 --events x.csv"})
    EXPECT_EQ(run(elsim + " furze_pivot_impact" + bad + " --output " + two + " 2>&1").status, 2) << bad;
}

// The same sweep on 2 MPI ranks (as root mpirun needs --allow-run-as-root; --oversubscribe lets
// 2 ranks share fewer cores): rank 0 writes the same bytes as one process on threads.
TEST(elsim_cli, sweep_on_two_mpi_ranks_writes_the_same_file) {
#ifndef ELGEN_TEST_MPIRUN
  GTEST_SKIP() << "elsim was built without MPI (ELGEN_WITH_MPI off)";
#else
  const std::string ranks = temp_path("sweep_mpi.csv"), threads = temp_path("sweep_threads.csv");
  const std::string grid = " furze_pivot_impact --t-end 8 --sweep r=0.5:0.9:3 --sweep theta_star=0.5:0.7:3";
  ASSERT_EQ(run(elsim + grid + " --output " + threads + " 2>&1").status, 0);
  const auto r = run(std::string(ELGEN_TEST_MPIRUN) + " --allow-run-as-root --oversubscribe -np 2 " + elsim + grid +
                     " --threads 1 --output " + ranks + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("sweep of 9 runs on 2 ranks"));
  EXPECT_EQ(read_file(ranks), read_file(threads));
  // A single run under mpirun is refused (every rank would write the same file).
  const auto single = run(std::string(ELGEN_TEST_MPIRUN) + " --allow-run-as-root --oversubscribe -np 2 " + elsim +
                          " bouncing_ball --output " + ranks + " 2>&1");
  EXPECT_NE(single.status, 0);
  EXPECT_THAT(single.output, HasSubstr("under mpirun elsim spreads the runs of a --sweep"));
  // Under mpirun a sweep's output that cannot be written fails; standard output (which mpirun
  // forwards without saying whether it could write it) is refused.
  const auto full = run(std::string(ELGEN_TEST_MPIRUN) + " --allow-run-as-root --oversubscribe -np 2 " + elsim + grid +
                        " --threads 1 --output /dev/full 2>&1");
  EXPECT_NE(full.status, 0) << full.output;
  EXPECT_THAT(full.output, HasSubstr("writing '/dev/full' failed"));
  const auto to_stdout = run(std::string(ELGEN_TEST_MPIRUN) + " --allow-run-as-root --oversubscribe -np 2 " + elsim +
                             grid + " --threads 1 2>&1");
  EXPECT_EQ(to_stdout.status, 2) << to_stdout.output;
  EXPECT_THAT(to_stdout.output, HasSubstr("under mpirun give the sweep's file with --output FILE"));
#endif
}

// Jump maps in book form in derive's text and LaTeX, as the worksheets show them (issue: the raw
// expanded form, -\dot{x} e, where the worksheet showed (e + 1)).
TEST(elgen_cli, derive_prints_jump_maps_in_book_form) {
  const auto text = run(elgen + " derive " + models + "/furze_pivot_impact.toml");
  ASSERT_EQ(text.status, 0) << text.output;
  EXPECT_THAT(text.output,
              HasSubstr("theta2_dot+ = ((r + 1)*l1*sin(theta1)*sin(theta2)*theta1_dot + l2*theta2_dot)/l2\n"));
  const auto latex = run(elgen + " derive " + models + "/furze_pivot_impact.toml --format latex");
  ASSERT_EQ(latex.status, 0) << latex.output;
  EXPECT_THAT(latex.output, HasSubstr("\\dot{\\theta}_{2}^{+} &= \\frac{\\left(r + 1\\right)"));
  const auto ball = run(elgen + " derive " + models + "/bouncing_ball.toml");
  EXPECT_THAT(ball.output, HasSubstr("z_dot+ = -e*z_dot\n"));
}

namespace {

// Every \begin{x} has its \end{x}, in order (one document: a title's \end{document} would close
// it), and the braces balance (\{ and \} aside), outside comments.
std::string latex_structure_problem(const std::string& doc) {
  std::vector<std::string> open;
  int braces = 0;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    if (doc[i] == '\\' && i + 1 < doc.size() && !std::isalpha(static_cast<unsigned char>(doc[i + 1]))) {
      ++i;  // \{ \} \% \$ \& \_ \\ : a character, not syntax
      continue;
    }
    if (doc[i] == '%') {  // a comment, to the end of the line
      while (i < doc.size() && doc[i] != '\n') ++i;
      continue;
    }
    braces += doc[i] == '{' ? 1 : doc[i] == '}' ? -1 : 0;
    if (braces < 0) return "a } without its { at " + std::to_string(i);
    for (const std::string kind : {"begin", "end"}) {
      const std::string tag = "\\" + kind + "{";
      if (doc.compare(i, tag.size(), tag) != 0) continue;
      const std::size_t close = doc.find('}', i);
      const std::string env = doc.substr(i + tag.size(), close - i - tag.size());
      if (kind == "begin") {
        open.push_back(env);
      } else {
        if (open.empty() || open.back() != env) return "\\end{" + env + "} closes nothing open at " + std::to_string(i);
        open.pop_back();
      }
    }
  }
  if (braces != 0) return "unbalanced braces";
  if (!open.empty()) return "\\begin{" + open.back() + "} never ends";
  return "";
}

}  // namespace

// --standalone makes derive's LaTeX a document: every shipped model's, and a title that is
// LaTeX's own syntax becomes text (issue: --format latex was a fragment, not a document).
TEST(elgen_cli, derive_latex_standalone_is_a_whole_document) {
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(models))
    if (entry.path().extension() == ".toml") files.push_back(entry.path().string());
  const std::string hostile = temp_path("latex_title.toml");
  std::ofstream(hostile) << "name = \"latex_title\"\ntitle = \"50% of $x & y_{z}} \\\\end{document} ~^\"\n"
                            "[coordinates]\nx = 0\n[lagrangian]\nL = \"x_dot^2/2 - x^2/2\"\n";
  files.push_back(hostile);
  ASSERT_GE(files.size(), 13u);
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const auto r = run(elgen + " derive " + file + " --format latex --standalone");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("\n\\documentclass{article}\n\\usepackage{amsmath}\n"));
    EXPECT_THAT(r.output, HasSubstr("\\begin{document}\n"));
    EXPECT_EQ(r.output.substr(r.output.size() - 15), "\\end{document}\n");
    EXPECT_EQ(latex_structure_problem(r.output), "");
  }
  const auto refused = run(elgen + " derive " + models + "/simple_pendulum.toml --standalone");
  EXPECT_EQ(refused.status, 2);
  EXPECT_THAT(refused.output, HasSubstr("--standalone needs --format latex"));
}

// Where TeX Live is installed (Debian's texlive-latex-base), the documents compile.
TEST(elgen_cli, derive_latex_standalone_compiles_with_pdflatex) {
  if (run("command -v pdflatex").status != 0) GTEST_SKIP() << "pdflatex is not installed (texlive-latex-base)";
  const std::string dir = temp_path("pdflatex");
  std::filesystem::create_directories(dir);
  for (const std::string name : {"seated_swing", "furze_pivot_impact", "planar_chain", "double_pendulum"}) {
    const std::string about = name == "double_pendulum" ? " --linearize theta1=0 --linearize theta2=0" : "";
    const auto r =
        run(elgen + " derive " + models + "/" + name + ".toml --format latex --standalone" + about + " > " + dir + "/" +
            name + ".tex && cd " + dir + " && pdflatex -interaction=nonstopmode -halt-on-error " + name + ".tex");
    EXPECT_EQ(r.status, 0) << name << ": " << r.output;
  }
}

// --linearize on the command line: the small oscillations in each format, a refusal with exit 1.
TEST(elgen_cli, derive_linearize_prints_the_small_oscillations) {
  const std::string op =
      elgen + " derive " + models + "/orthogonal_pendulum.toml --linearize theta1=0 --linearize theta2=0";
  const auto text = run(op);
  ASSERT_EQ(text.status, 0) << text.output;
  EXPECT_THAT(text.output, HasSubstr("small oscillations about theta1 = 0, theta2 = 0 (velocities 0)"));
  EXPECT_THAT(text.output, HasSubstr("omega_1 = sqrt(g/l2) = 1.979899 at the defaults; shape theta1: 0, theta2: 1"));
  const auto json = run(op + " --format json");
  ASSERT_EQ(json.status, 0) << json.output;
  EXPECT_THAT(json.output, HasSubstr("\"linearization\": {\"about\": {\"theta1\": \"0\", \"theta2\": \"0\"}"));
  EXPECT_THAT(json.output, HasSubstr("{\"expression\": \"sqrt(g/l1)\", \"value\": 2.2135943621178655"));
  EXPECT_THAT(run(op + " --format latex").output, HasSubstr("\\omega_{2} &= \\sqrt{\\frac{g}{l_{1}}} = 2.2135944"));
  const auto refused = run(elgen + " derive " + models + "/simple_pendulum.toml --linearize theta=0.3");
  EXPECT_EQ(refused.status, 1);
  EXPECT_THAT(refused.output, HasSubstr("simple_pendulum.toml: not an equilibrium: the force on theta there is"));
}
