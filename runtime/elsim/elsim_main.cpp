// elsim: simulate a model built in from models/.
//   elsim MODEL [--param k=v]... [--initial x=v]... [--t-end T] [--rtol R] [--atol A]
//         [--method dopri5|dop853] [--sample-dt DT] [--output traj.csv]
//   elsim PATH.toml [options]      (any model file: compiled and cached on its first run)
//   elsim - [options]              (a model file on standard input)
//   elsim MODEL|PATH.toml --describe [--format json]
//   elsim MODEL --periodic-orbit EVENT [--returns K] [--period T] [--initial ...]
//   elsim MODEL --sweep NAME=FROM:TO:COUNT [--sweep ...] [--threads N] [--poincare EVENT]
//   elsim --list

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <optional>
#include <unistd.h>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <thread>

#ifdef ELSIM_WITH_MPI
#include <mpi.h>
#endif

#include "elgen/runtime/names.hpp"
#include "elgen/runtime/program.hpp"
#include "elsim_model.hpp"
#include "model_loader.hpp"
#include "sweep.hpp"

namespace {

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s.empty() ? "none" : s;
}

bool parse_number(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(text.c_str(), &end);
  return end && *end == '\0' && errno == 0 && std::isfinite(value);
}

std::string did_you_mean(const std::string& given, const std::vector<std::string>& names) {
  if (given.size() < 2) return "";  // a single letter is too short to guess from
  const std::string nearest = elgen::runtime::nearest_name(given, names, given.size() <= 4 ? 1 : 2);
  return nearest.empty() ? "" : "; did you mean '" + nearest + "'?";
}

// Every long option of an app ("--t-end", ...).
std::vector<std::string> option_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options())
    for (const auto& n : o->get_lnames()) names.push_back("--" + n);
  return names;
}

// "elsim: simple_pendulum t = 3.2 of 10 (32%)" on standard error, rewritten in place, for runs
// longer than a second when standard error is a terminal (never into files or pipes); cleared
// before the summary line.
class progress_line {
 public:
  progress_line(std::string model, double t_start, double t_end)
      : model_(std::move(model)), t_start_(t_start), t_end_(t_end), start_(clock::now()), last_(start_) {}
  void operator()(double t) {
    if ((++calls_ & 63) != 0) return;  // the clock is read every 64 rows
    const auto now = clock::now();
    if (now - start_ < std::chrono::seconds(1) || now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    const double fraction = (t - t_start_) / (t_end_ - t_start_);
    std::fprintf(stderr, "\relsim: %s t = %.6g of %.6g (%.0f%%)\033[K", model_.c_str(), t, t_end_, 100 * fraction);
    std::fflush(stderr);
    shown_ = true;
  }
  void clear() {
    if (shown_) std::fputs("\r\033[K", stderr);
    shown_ = false;
  }

 private:
  using clock = std::chrono::steady_clock;
  std::string model_;
  double t_start_, t_end_;
  clock::time_point start_, last_;
  unsigned calls_ = 0;
  bool shown_ = false;
};

struct usage_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "name=value" -> (index into names, value).
std::pair<std::size_t, double> assignment(const std::string& option, const std::string& text,
                                          const std::vector<std::string>& names,
                                          const std::string& what, const std::string& plural,
                                          const std::string& model) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw usage_error(option + " " + text + ": expected name=value");
  const std::string name = text.substr(0, eq), value_text = text.substr(eq + 1);
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end())
    throw usage_error(option + " " + text + ": '" + name + "' is not " + what + " of model '" +
                      model + "'" + did_you_mean(name, names) + " (" + plural + ": " + join(names) + ")");
  double value = 0;
  if (!parse_number(value_text, value))
    throw usage_error(option + " " + text + ": '" + value_text + "' is not a finite number");
  return {static_cast<std::size_t>(it - names.begin()), value};
}

// The number of processes an MPI launcher (mpirun) started this one among (1: none).
int launched_ranks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
    if (const char* v = std::getenv(name); v && *v) return std::max(1, std::atoi(v));
  return 1;
}

// The points of the grid, this rank's share (cyclic: neighbouring points, which often cost
// alike, go to different ranks), and after the runs every rank's points on rank 0.
struct ranks {
  int rank = 0, size = 1;
  std::vector<std::size_t> share(std::size_t total) const {
    std::vector<std::size_t> mine;
    for (std::size_t k = static_cast<std::size_t>(rank); k < total; k += static_cast<std::size_t>(size)) mine.push_back(k);
    return mine;
  }
  // Rank 0 gets all points in grid order; the others get nothing back.
  std::vector<elsim::sweep_point> gather(std::vector<elsim::sweep_point> mine, std::size_t total) const {
    if (size == 1) return mine;
#ifdef ELSIM_WITH_MPI
    std::vector<char> bytes;
    for (const auto& p : mine) elsim::pack(p, bytes);
    int count = static_cast<int>(bytes.size());
    std::vector<int> counts(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size));
    MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<char> all;
    if (rank == 0) {
      int at = 0;
      for (int r = 0; r < size; ++r) {
        offsets[static_cast<std::size_t>(r)] = at;
        at += counts[static_cast<std::size_t>(r)];
      }
      all.resize(static_cast<std::size_t>(at));
    }
    MPI_Gatherv(bytes.data(), count, MPI_CHAR, all.data(), counts.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
    if (rank != 0) return {};
    std::vector<elsim::sweep_point> points(total);
    for (int r = 0; r < size; ++r) {
      const char* at = all.data() + offsets[static_cast<std::size_t>(r)];
      for (std::size_t k = static_cast<std::size_t>(r); k < total; k += static_cast<std::size_t>(size))
        points[k] = elsim::unpack(at);
    }
    return points;
#else
    static_cast<void>(total);
    return mine;
#endif
  }
};

// `--sweep`: the grid on threads (and MPI ranks), rows in grid order; exit status 3 when a run
// stopped on a numerical failure (its row says how), 1 when the output cannot be written.
int run_sweep(const elsim::model_entry& model, elsim::run_request base, const std::vector<std::string>& texts,
              unsigned threads) {
  std::vector<elsim::sweep_axis> axes;
  std::size_t total = 1;
  for (const auto& t : texts) {
    try {
      axes.push_back(elsim::parse_sweep(t, model));
    } catch (const std::invalid_argument& e) {
      std::cerr << "elsim: --sweep " << t << ": " << e.what() << "\n";
      return 2;
    }
    for (std::size_t i = 0; i + 1 < axes.size(); ++i)
      if (axes[i].name == axes.back().name) {
        std::cerr << "elsim: --sweep " << t << ": '" << axes.back().name << "' is swept twice\n";
        return 2;
      }
    total *= axes.back().count;
    if (total > 10'000'000) {
      std::cerr << "elsim: --sweep: more than 10^7 runs in the grid\n";
      return 2;
    }
  }
  ranks world;
#ifdef ELSIM_WITH_MPI
  if (launched_ranks() > 1) {
    MPI_Init(nullptr, nullptr);
    MPI_Comm_rank(MPI_COMM_WORLD, &world.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &world.size);
  }
#endif
  struct finalize {
    bool active;
    ~finalize() {
#ifdef ELSIM_WITH_MPI
      if (active) MPI_Finalize();
#endif
    }
  } finalize_at_exit{world.size > 1};
  const std::vector<std::size_t> mine = world.share(total);
  if (threads == 0) {  // all cores, shared among the ranks on this machine
    const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
    const unsigned on_machine = local ? static_cast<unsigned>(std::max(1, std::atoi(local))) : 1u;
    threads = std::max(1u, std::thread::hardware_concurrency() / on_machine);
  }
  threads = static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(threads, mine.size())));
  base.options.sample_dt = base.options.t_end - base.options.t_start;  // rows at the start and the end only
  std::mutex shown;
  std::size_t finished = 0;
  const bool terminal = isatty(STDERR_FILENO);
  auto done = [&] {
    if (!terminal) return;
    std::lock_guard<std::mutex> lock(shown);
    ++finished;
    std::fprintf(stderr, "\relsim: sweep %zu/%zu runs (%.0f%%)\033[K", finished, mine.size(),
                 100.0 * static_cast<double>(finished) / static_cast<double>(mine.size()));
  };
  std::vector<std::string> columns;
  std::vector<elsim::sweep_point> points =
      elsim::run_grid(model, base, axes, mine, threads, columns, world.rank == 0 ? done : std::function<void()>());
  if (terminal && world.rank == 0) std::fputs("\r\033[K", stderr);
  if (columns.empty()) {  // a rank without points (more ranks than runs) learns the columns from a run
    std::vector<double> values;
    elsim::run_request probe = elsim::grid_request(base, axes, 0, values);
    std::vector<double> rows;
    probe.capture = &rows;
    probe.capture_columns = &columns;
    probe.options.t_end = probe.options.t_start + 1e-9 * std::max(1.0, std::abs(probe.options.t_start));
    probe.options.sample_dt = 0;
    model.run(probe);
  }
  points = world.gather(std::move(points), total);
  if (world.rank != 0) return 0;  // rank 0 writes the file and reports
  std::FILE* out = base.output == "-" ? stdout : std::fopen(base.output.c_str(), "w");
  if (!out) {
    std::cerr << "elsim: cannot open '" << base.output << "' for writing\n";
    return 1;
  }
  elsim::write_sweep(out, axes, columns, points, !base.poincare.empty(), true);
  const bool written = std::fflush(out) == 0 && !std::ferror(out);
  if (out != stdout && std::fclose(out) != 0) return 1;
  if (!written) {
    std::cerr << "elsim: writing '" << base.output << "' failed\n";
    return 1;
  }
  std::size_t failed = 0;
  const elsim::sweep_point* first_failure = nullptr;
  for (const auto& p : points)
    if (p.failed && ++failed == 1) first_failure = &p;
  std::fprintf(stderr, "%s: sweep of %zu runs on %d rank%s of %u thread%s; %zu stopped on a numerical failure\n",
               model.name.c_str(), total, world.size, world.size == 1 ? "" : "s", threads, threads == 1 ? "" : "s",
               failed);
  if (first_failure) {
    std::fprintf(stderr, "elsim: %s: the first: %s (its row's outcome column says so for each)\n", model.name.c_str(),
                 first_failure->message.c_str());
    return 3;
  }
  return 0;
}

}  // namespace

int program_main(int argc, char** argv) {
  CLI::App app{"elsim: simulates a model generated by elgen"};
  std::string model_name, method = "dop853", output = "-";
  std::vector<std::string> params, initials;
  bool list = false, describe = false;
  std::string describe_format = "text";
  elgen::runtime::run_options options;
  options.integrator.rtol = 1e-10;
  options.integrator.atol = 1e-10;
#ifdef ELSIM_VERSION
  app.set_version_flag("--version", std::string("elsim (elgen ") + ELSIM_VERSION + ")");
#endif
  app.add_option("model", model_name, "model name (elsim --list names them)");
  app.add_flag("--list", list, "list the built-in models (name, title, model file hash)");
  bool cache_info = false, cache_clear = false;
  app.add_flag("--cache-info", cache_info,
               "where the cache of compiled model files is, its entries and size, and how models are compiled");
  app.add_flag("--cache-clear", cache_clear, "remove every entry of the cache of compiled model files");
  app.add_flag("--describe", describe, "describe the model: parameters, coordinates, controls, events, outputs");
  app.add_option("--format", describe_format, "for --describe: text or json")->check(CLI::IsMember({"text", "json"}));
  // One value per occurrence: `--param m=2 simple_pendulum` leaves the model name alone.
  app.add_option("--param", params, "set a parameter: name=value (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--initial", initials, "set an initial value: q=v, q_dot=v or control=v")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--t-start", options.t_start,
                 "start time (default 0): restarts a model with explicit time from a row of its output");
  app.add_option("--t-end", options.t_end, "end time (default 10)");
  app.add_option("--rtol", options.integrator.rtol, "relative tolerance (default 1e-10)");
  app.add_option("--atol", options.integrator.atol, "absolute tolerance (default 1e-10)");
  app.add_option("--sample-dt", options.sample_dt,
                 "output interval (default 0.01; 0: every accepted step)");
  app.add_option("--output", output, "trajectory CSV file (default: standard output)");
  std::string events;
  app.add_option("--events", events, "event log CSV file (default: none)");
  long long max_events = 1'000'000;
  app.add_option("--max-events", max_events, "stop after this many events (default 1000000)");
  std::string poincare;
  app.add_option("--poincare", poincare,
                 "a Poincare section: one output row per firing of this event (the time and the state after it) "
                 "instead of the samples");
  bool sensitivity = false;
  app.add_flag("--sensitivity", sensitivity,
               "add the state transition matrix dy(t)/dy(t_start) as columns phi:<y_i>:<y_j>");
  std::string orbit_event;
  app.add_option("--periodic-orbit", orbit_event,
                 "find a periodic orbit through this event's section from the initial state (JSON on standard "
                 "output; exit status 3 when Newton's method does not converge)");
  long long returns = 1;
  app.add_option("--returns", returns, "for --periodic-orbit: returns to the section per period (default 1)");
  double period = 0;
  app.add_option("--period", period,
                 "for --periodic-orbit on a model with explicit time: the orbit's period (a multiple of the forcing's)");
  std::vector<std::string> sweeps;
  app.add_option("--sweep", sweeps,
                 "run a grid: NAME=FROM:TO:COUNT for a parameter or initial value (repeat for a product grid); one "
                 "output row per run (or per section point with --poincare)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  unsigned threads = 0;
  app.add_option("--threads", threads, "for --sweep: worker threads (default: all cores)");
  std::string zeno = "follow";
  app.add_option("--zeno", zeno, "at a Zeno point: follow (stick to the stop, release) or stop")
      ->check(CLI::IsMember({"follow", "stop"}));
  app.add_option("--method", method, "dopri5 or dop853 (default)")
      ->check(CLI::IsMember({"dopri5", "dop853"}));
  bool specialize = false;
  app.add_flag("--specialize", specialize,
               "for a model file: compile the runtime for the model's sizes (a first run of seconds; event-heavy "
               "runs up to twice as fast) instead of running its functions on elsim's shared runtime");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (const std::string unknown = elgen::runtime::unknown_option(option_names(app), argc, argv); !unknown.empty()) {
      std::cerr << "elsim: " << unknown << " (elsim --help lists the options)\n";
      return 2;
    }
    const int status = app.exit(e);  // prints the message (or the help)
    return status == 0 ? 0 : 2;      // every usage error exits with 2
  }
  if (max_events < 1) {
    std::cerr << "elsim: --max-events must be at least 1\n";
    return 2;
  }
  options.max_events = static_cast<std::size_t>(max_events);
  if (!events.empty() && events == output && output != "-") {
    std::cerr << "elsim: --output and --events name the same file '" << output << "'\n";
    return 2;
  }
  if (options.sample_dt > 0 && (options.t_end - options.t_start) / options.sample_dt > 1e8) {
    std::cerr << "elsim: --sample-dt " << options.sample_dt << " would write more than 10^8 rows; give a larger one\n";
    return 2;
  }

  if (cache_info || cache_clear) {
    if (!model_name.empty() || list || (cache_info && cache_clear)) {
      std::cerr << "elsim: --cache-info and --cache-clear go alone\n";
      return 2;
    }
    const elsim::loader_settings settings = elsim::default_loader_settings();
    if (cache_info) {
      std::cout << elsim::loader_info(settings);
      return 0;
    }
    std::string error;
    const elsim::cache_directory cache = elsim::open_cache(settings.cache_dir);
    const long removed = elsim::clear_cache(cache, error);
    if (removed < 0) {
      std::cerr << "elsim: --cache-clear: " << error << "\n";
      return 1;
    }
    std::cerr << "elsim: removed " << removed << " cache entr" << (removed == 1 ? "y" : "ies") << " from " << cache.path
              << "\n";
    return 0;
  }
  const auto& models = elsim::shipped_models();
  if (list) {
    // name, title and the FNV-1a of the model file each built-in model was generated from
    for (const auto& m : models) std::cout << m.name << "\t" << m.title << "\t" << m.hash << "\n";
    return 0;
  }
  if (model_name.empty()) {
    std::cerr << "elsim: name a model (elsim --list shows them) or a model file (PATH.toml)\n";
    return 2;
  }
  const elgen::runtime::method integration =
      method == "dopri5" ? elgen::runtime::method::dopri5 : elgen::runtime::method::dop853;
  const elsim::model_entry* found = nullptr;
  if (model_name == "-" || elsim::names_a_file(model_name)) {
    // Any model file: generated, compiled and cached on its first run, then run as built in.
    elsim::loader_settings settings = elsim::default_loader_settings();
    settings.linearization = sensitivity || !orbit_event.empty();
    settings.specialize = specialize;
    settings.integration = integration;
    const elsim::loaded_model loaded =
        model_name == "-" ? elsim::load_model_text(std::string(std::istreambuf_iterator<char>(std::cin), {}), settings)
                          : elsim::load_model_file(model_name, settings);
    if (!loaded.entry) {
      std::cerr << "elsim: " << model_name << ": " << loaded.error << "\n";
      return 1;
    }
    found = loaded.entry;
  } else {
    if (specialize) {
      std::cerr << "elsim: --specialize goes with a model file (PATH.toml); a built-in model is compiled for its sizes\n";
      return 2;
    }
    const auto it = std::find_if(models.begin(), models.end(),
                                 [&](const elsim::model_entry& m) { return m.name == model_name; });
    if (it == models.end()) {
      std::vector<std::string> names;
      for (const auto& m : models) names.push_back(m.name);
      std::cerr << "elsim: unknown model '" << model_name << "'" << did_you_mean(model_name, names)
                << " (models: " << join(names) << "; or name a model file, PATH.toml, or - for standard input)\n";
      return 2;
    }
    found = &*it;
  }
  const elsim::model_entry& model = *found;
  if (describe) {
    std::cout << (describe_format == "json" ? elsim::describe_json(model) : elsim::describe_text(model));
    return 0;
  }
  std::vector<std::string> event_names;
  for (const auto& e : model.events) event_names.push_back(e.name);
  for (const auto& [option, name] : {std::pair<std::string, std::string>{"--poincare", poincare},
                                     std::pair<std::string, std::string>{"--periodic-orbit", orbit_event}}) {
    if (name.empty() || std::find(event_names.begin(), event_names.end(), name) != event_names.end()) continue;
    std::cerr << "elsim: " << option << " " << name << ": model '" << model.name << "' has no event '" << name << "'"
              << did_you_mean(name, event_names) << " (events: " << (event_names.empty() ? "none" : join(event_names))
              << ")\n";
    return 2;
  }
  if (const int launched = launched_ranks(); launched > 1) {
#ifdef ELSIM_WITH_MPI
    if (sweeps.empty()) {
      std::cerr << "elsim: under mpirun elsim spreads the runs of a --sweep over the ranks; " << launched
                << " ranks of one run would write the same output\n";
      return 2;
    }
    if (output == "-") {  // mpirun forwards the ranks' standard output and does not say when it could not write it
      std::cerr << "elsim: under mpirun give the sweep's file with --output FILE (standard output passes through "
                   "mpirun, which does not report a failed write)\n";
      return 2;
    }
#else
    std::cerr << "elsim: this elsim was built without MPI (configure with ELGEN_WITH_MPI=ON and OpenMPI installed); "
              << "its " << launched << " ranks would each run the whole " << (sweeps.empty() ? "run" : "sweep") << "\n";
    return 2;
#endif
  }
  if (!sweeps.empty() && (!orbit_event.empty() || sensitivity || !events.empty())) {
    std::cerr << "elsim: --sweep does not combine with --periodic-orbit, --sensitivity or --events\n";
    return 2;
  }
  if (sweeps.empty() && threads != 0) {
    std::cerr << "elsim: --threads goes with --sweep\n";
    return 2;
  }
  if (orbit_event.empty() && (returns != 1 || period != 0)) {
    std::cerr << "elsim: --returns and --period go with --periodic-orbit EVENT\n";
    return 2;
  }
  if (!orbit_event.empty()) {
    if (returns < 1) {
      std::cerr << "elsim: --returns must be at least 1\n";
      return 2;
    }
    if (!model.autonomous && !(period > 0)) {
      std::cerr << "elsim: --periodic-orbit: model '" << model.name
                << "' depends on time explicitly: give the orbit's period with --period T (a multiple of the "
                   "forcing's period)\n";
      return 2;
    }
    if (model.autonomous && period != 0) {
      std::cerr << "elsim: --period: model '" << model.name << "' does not depend on time; its orbits' periods are found\n";
      return 2;
    }
    if (sensitivity || !poincare.empty()) {
      std::cerr << "elsim: --periodic-orbit writes JSON only; it does not combine with --sensitivity or --poincare\n";
      return 2;
    }
  }
  elsim::run_request request;
  request.poincare = poincare;
  request.parameters = model.default_parameters;
  request.state = model.default_state;
  request.controls = model.default_controls;
  request.output = output;
  request.events = events;
  options.zeno_follow = zeno == "follow";
  options.integration = integration;
  try {
    for (const auto& p : params) {
      const auto [k, v] = assignment("--param", p, model.parameters, "a parameter", "parameters", model.name);
      request.parameters[k] = v;
    }
    std::vector<std::string> state_names = model.coordinates;
    state_names.insert(state_names.end(), model.velocities.begin(), model.velocities.end());
    state_names.insert(state_names.end(), model.controls.begin(), model.controls.end());
    for (const auto& s : initials) {
      const auto [k, v] =
          assignment("--initial", s, state_names, "a coordinate, velocity or control",
                     "state variables", model.name);
      if (k < request.state.size())
        request.state[k] = v;
      else
        request.controls[k - request.state.size()] = v;
    }
    const std::string problem = elgen::runtime::check_run_options(options);
    if (!problem.empty()) throw usage_error(problem);
  } catch (const usage_error& e) {
    std::cerr << "elsim: " << e.what() << "\n";
    return 2;
  }
  request.options = options;
  request.sensitivity = sensitivity;
  if (!model.runs(options.integration)) {  // (a model compiled at run time has the pair it was asked for)
    std::cerr << "elsim: this model was compiled without the " << method << " pair\n";
    return 2;
  }
  if ((sensitivity || !orbit_event.empty()) && !model.linearized) {
    std::cerr << "elsim: this simulator was built without the linearization (--sensitivity, --periodic-orbit)\n";
    return 2;
  }
  if (!orbit_event.empty()) {
    elsim::orbit_request o;
    o.parameters = request.parameters;
    o.state = request.state;
    o.controls = request.controls;
    o.t_start = options.t_start;
    o.options.event = static_cast<std::size_t>(
        std::find(event_names.begin(), event_names.end(), orbit_event) - event_names.begin());
    o.options.returns = static_cast<std::size_t>(returns);
    o.options.period = period;
    o.options.t_limit = options.t_end - options.t_start;
    o.options.run = options;
    // Newton's tolerance follows the integration's: the residual cannot be smaller than its error.
    o.options.tolerance = std::max(1e-12, 100 * std::max(options.integrator.rtol, options.integrator.atol));
    elgen::runtime::orbit_result r;
    try {
      r = model.orbit(o);
    } catch (const std::exception& e) {
      std::cerr << "elsim: " << e.what() << "\n";
      return 1;
    }
    if (!r.converged) {
      std::cerr << "elsim: " << model.name << ": no periodic orbit through '" << orbit_event << "' found: " << r.message
                << "\n";
      return 3;
    }
    std::cout << elsim::orbit_json(model, orbit_event, o.options.returns, r);
    return 0;
  }
  if (!sweeps.empty()) return run_sweep(model, request, sweeps, threads);
  std::optional<progress_line> progress;
  if (isatty(STDERR_FILENO)) {
    progress.emplace(model.name, options.t_start, options.t_end);
    request.progress = [&](double t) { (*progress)(t); };
  }
  elsim::run_summary summary;
  try {
    summary = model.run(request);
  } catch (const std::exception& e) {
    if (progress) progress->clear();
    std::cerr << "elsim: " << e.what() << "\n";
    return 1;
  }
  if (progress) progress->clear();
  const auto& r = summary.result;
  std::fprintf(stderr,
               "%s: %s at t = %.10g; %zu steps (%zu rejected), %zu evaluations, %zu rows, "
               "%zu events; energy %.12g -> %.12g\n",
               model.name.c_str(), elgen::runtime::outcome_name(r.status), r.t_stop,
               r.stats.accepted, r.stats.rejected, r.stats.evaluations, summary.rows,
               summary.events, summary.energy_start, summary.energy_end);
  if (!summary.sensitivity_problem.empty()) {
    std::fprintf(stderr, "elsim: %s: the state transition matrix is not followed through %s; the phi columns are "
                 "NaN from there on\n", model.name.c_str(), summary.sensitivity_problem.c_str());
    return 3;
  }
  if (r.status == elgen::runtime::outcome::terminal_event || r.status == elgen::runtime::outcome::zeno) {
    std::fprintf(stderr, "elsim: %s: %s\n", model.name.c_str(), r.message.c_str());
    return 0;
  }
  if (r.status != elgen::runtime::outcome::completed) {
    std::fprintf(stderr, "elsim: %s: the run stopped: %s (the output up to there is kept)\n",
                 model.name.c_str(), r.message.c_str());
    return 3;
  }
  return 0;
}

int main(int argc, char** argv) {
  return elgen::runtime::run_program("elsim", [&] { return program_main(argc, argv); });
}
