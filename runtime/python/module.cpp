// _elgen: the compiled part of the Python module elgen (elgen/__init__.py is the rest). It holds
// model files loaded through elsim's loader and cache, and runs elsim's runs and commands in this
// process: a plain run's output stays in memory and reaches numpy without a copy.

#include <dlfcn.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "elgen/runtime/text.hpp"
#include "elsim_model.hpp"
#include "embedded.hpp"
#include "model_loader.hpp"
#include "simulator.hpp"
#include "streams.hpp"

namespace py = pybind11;

namespace {

// A model file and the cache entries its runs have needed so far (a plain run's table; the
// linearized entry of sensitivities; ...), each loaded once.
class model_file {
 public:
  // The file is read once, now: every entry is loaded from these bytes (an edit of the file
  // afterwards is not half seen), and derivations and checks are made from them too.
  explicit model_file(std::string path) : path_(std::move(path)) {
    std::error_code ec;
    readable_ = std::filesystem::is_regular_file(path_, ec);
    if (readable_) bytes_ = elgen::runtime::read_file(path_);
  }

  // The entry `c`'s run needs, loaded (and compiled on its first use) now if it was not; null
  // with `error` set when it cannot be. What the loader prints (that it compiles) goes to `notes`.
  const elsim::model_entry* entry(const elsim::command_line& c, std::string& error, std::string& notes) {
    const elsim::loader_settings s = elsim::settings_for(c);
    const std::lock_guard<std::mutex> lock(loading_);  // runs on threads may load alike
    const auto key = std::make_tuple(s.linearization, s.continuation, s.parameter_sensitivity, s.specialize,
                                     s.slack_follow, static_cast<int>(s.integration));
    if (const auto it = entries_.find(key); it != entries_.end()) return it->second;
    std::ostringstream out, err;
    elsim::loaded_model loaded;
    {
      const elsim::redirect_streams redirected(out, err);
      loaded = readable_ ? elsim::load_model_bytes(bytes_, path_, s) : elsim::load_model_file(path_, s);
    }
    notes = err.str();
    if (!loaded.entry) {
      error = "elsim: " + path_ + ": " + loaded.error;
      return nullptr;
    }
    entries_[key] = loaded.entry;
    return loaded.entry;
  }
  const std::string& path() const { return path_; }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string path_, bytes_;
  bool readable_ = false;
  std::mutex loading_;
  std::map<std::tuple<bool, bool, bool, bool, bool, int>, const elsim::model_entry*> entries_;
};

// A plain run's options, as elsim's command line would have them.
elsim::command_line run_options(const py::dict& o) {
  elsim::command_line c;
  for (const auto& [key, value] : o) {
    const std::string k = py::cast<std::string>(key);
    if (k == "t_start")
      c.options.t_start = py::cast<double>(value);
    else if (k == "t_end")
      c.options.t_end = py::cast<double>(value);
    else if (k == "rtol")
      c.options.integrator.rtol = py::cast<double>(value);
    else if (k == "atol")
      c.options.integrator.atol = py::cast<double>(value);
    else if (k == "sample_dt")
      c.options.sample_dt = py::cast<double>(value);
    else if (k == "max_events")
      c.max_events = py::cast<long long>(value);
    else if (k == "method")
      c.method = py::cast<std::string>(value);
    else if (k == "zeno")
      c.zeno = py::cast<std::string>(value);
    else if (k == "slack")
      c.slack = py::cast<std::string>(value);
    else if (k == "poincare")
      c.poincare = py::cast<std::string>(value);
    else if (k == "sensitivity")
      c.sensitivity = py::cast<bool>(value);
    else if (k == "specialize")
      c.specialize = py::cast<bool>(value);
    else if (k == "sensitivity_to")
      c.sensitivity_to = py::cast<std::vector<std::string>>(value);
    else if (k == "params")
      c.params = py::cast<std::vector<std::string>>(value);
    else if (k == "initial")
      c.initials = py::cast<std::vector<std::string>>(value);
    else
      throw py::key_error("no run option '" + k + "'");
  }
  return c;
}

// A numpy view of `rows` (rows x width, row-major) that keeps `owner` alive.
py::array_t<double> view(std::vector<double>& rows, std::size_t width, const py::object& owner) {
  const auto w = static_cast<py::ssize_t>(width);
  const py::ssize_t n = width == 0 ? 0 : static_cast<py::ssize_t>(rows.size()) / w;
  return py::array_t<double>({n, w},
                             {w * static_cast<py::ssize_t>(sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
                             rows.data(), owner);
}

void write_csv(const std::string& path, const std::vector<std::string>& columns, const std::vector<double>& rows) {
  elgen::runtime::csv_writer csv(path);
  csv.header(columns);
  for (std::size_t at = 0; at + columns.size() <= rows.size() && !columns.empty(); at += columns.size())
    csv.row(rows.data() + at, columns.size());
  csv.flush();
}

// The event log's CSV as elsim writes it (--events).
void write_events_csv(const std::string& path, const elsim::kept_output& k) {
  elgen::runtime::csv_writer csv(path);
  csv.header(k.event_columns);
  const std::size_t width = k.event_columns.size() - 1;  // the numbers: all columns but the label
  std::vector<double> values;
  for (std::size_t e = 0; e < k.event_labels.size(); ++e) {
    const double* v = k.event_values.data() + e * width;
    values.assign(v + 4, v + width - 2);
    const bool zeno = k.event_labels[e].rfind("zeno:", 0) == 0;
    csv.event_row(static_cast<std::size_t>(v[0]), v[1], k.event_labels[e], v[2], v[3], values, zeno,
                  zeno ? static_cast<std::size_t>(v[width - 2]) : 0, zeno ? v[width - 1] : 0);
  }
  csv.flush();
}

py::dict entry_facts(const elsim::model_entry& m) {
  py::dict d;
  d["name"] = m.name;
  d["title"] = m.title;
  d["hash"] = m.hash;
  d["describe_json"] = elsim::describe_json(m);
  d["autonomous"] = m.autonomous;
  return d;
}

// Python's signals seen during a run (the GIL released): every 64 output rows, at most every 50
// ms, the GIL is taken and the handlers run; a KeyboardInterrupt (Ctrl-C, a notebook's
// interrupt) ends the run by an exception through it, the rows so far kept. Any other exception
// a handler raises stays pending for Python.
class interrupt_watch {
 public:
  struct stop : std::runtime_error {
    stop() : std::runtime_error("interrupted") {}
  };
  void poll() {
    if ((++calls_ & 63) != 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(50)) return;
    last_ = now;
    const py::gil_scoped_acquire held;
    if (PyErr_CheckSignals() == 0) return;
    if (PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) {
      PyErr_Clear();  // raised again by Python as elgen.RunInterrupted, with the run so far
      interrupted_ = true;
    } else {
      pending_ = true;
    }
    throw stop();
  }
  // After the run, with the GIL: a handler's other exception raised now.
  bool interrupted() const {
    if (pending_) throw py::error_already_set();
    return interrupted_;
  }

 private:
  unsigned calls_ = 0;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  bool interrupted_ = false, pending_ = false;
};

// Makes this library's symbols visible to the model libraries it loads (they use the runtime's
// compiled parts from the program that loads them): Python loads extension modules privately.
void share_own_symbols() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&share_own_symbols), &info) && info.dli_fname)
    dlopen(info.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);
}

}  // namespace

namespace elsim {

// The Python module builds no model in: every model is a file.
const std::vector<model_entry>& shipped_models() {
  static const std::vector<model_entry> none;
  return none;
}

const rank_transport* simulator_ranks() { return nullptr; }

}  // namespace elsim

PYBIND11_MODULE(_elgen, m) {
  share_own_symbols();
  m.doc() = "elgen's compiled part: model files loaded and run through elsim's loader, cache and runs";

  py::class_<elsim::kept_run, std::shared_ptr<elsim::kept_run>>(m, "KeptRun")
      .def_property_readonly("columns", [](const elsim::kept_run& r) { return r.output.columns; })
      .def_property_readonly("rows",
                             [](py::object self) {
                               auto& r = self.cast<elsim::kept_run&>();
                               return view(r.output.rows, r.output.columns.size(), self);
                             })
      .def_property_readonly("event_columns", [](const elsim::kept_run& r) { return r.output.event_columns; })
      .def_property_readonly("event_labels", [](const elsim::kept_run& r) { return r.output.event_labels; })
      .def_property_readonly("event_values",
                             [](py::object self) {
                               auto& r = self.cast<elsim::kept_run&>();
                               const std::size_t n = r.output.event_columns.size();
                               return view(r.output.event_values, n == 0 ? 0 : n - 1, self);
                             })
      .def_property_readonly("status", [](const elsim::kept_run& r) { return r.status; })
      .def_property_readonly("message", [](const elsim::kept_run& r) { return r.message; })
      .def_property_readonly(
          "outcome",
          [](const elsim::kept_run& r) { return std::string(elgen::runtime::outcome_name(r.summary.result.status)); })
      .def_property_readonly("outcome_message", [](const elsim::kept_run& r) { return r.summary.result.message; })
      .def_property_readonly("sensitivity_problem",
                             [](const elsim::kept_run& r) { return r.summary.sensitivity_problem; })
      .def_property_readonly("stats",
                             [](const elsim::kept_run& r) {
                               const auto& s = r.summary;
                               py::dict d;
                               d["t_stop"] = s.result.t_stop;
                               d["steps"] = s.result.stats.accepted;
                               d["rejected"] = s.result.stats.rejected;
                               d["evaluations"] = s.result.stats.evaluations;
                               d["rows"] = s.rows;
                               d["events"] = s.events;
                               d["energy_start"] = s.energy_start;
                               d["energy_end"] = s.energy_end;
                               return d;
                             })
      .def("write_csv",
           [](const elsim::kept_run& r, const std::string& path) { write_csv(path, r.output.columns, r.output.rows); })
      .def("write_events_csv",
           [](const elsim::kept_run& r, const std::string& path) { write_events_csv(path, r.output); });

  py::class_<model_file>(m, "ModelFile")
      .def(py::init<std::string>())
      .def_property_readonly("path", &model_file::path)
      .def_property_readonly("bytes", [](const model_file& f) { return py::bytes(f.bytes()); })
      // (status, facts or message, loader notes) of the entry a run with these options needs.
      .def("load",
           [](model_file& f, const py::dict& options) {
             const elsim::command_line c = run_options(options);
             std::string error, notes;
             const elsim::model_entry* e = nullptr;
             {
               py::gil_scoped_release free;
               e = f.entry(c, error, notes);
             }
             if (!e) return py::make_tuple(1, py::str(error), notes);
             return py::make_tuple(0, entry_facts(*e), notes);
           })
      // For bench/python_bench.py: the seconds each of `repeats` runs with these options takes in
      // C++ (run_kept, the entry loaded), the baseline of a simulate call's overhead.
      .def("time_runs",
           [](model_file& f, const py::dict& options, int repeats) {
             const elsim::command_line c = run_options(options);
             std::string error, notes;
             const elsim::model_entry* e = f.entry(c, error, notes);
             if (!e) throw std::runtime_error(error);
             std::vector<double> seconds;
             py::gil_scoped_release free;
             for (int k = 0; k < repeats; ++k) {
               const auto start = std::chrono::steady_clock::now();
               const elsim::kept_run r = elsim::run_kept(*e, c);
               seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
             }
             return seconds;
           })
      // (loader notes, the run, whether Ctrl-C interrupted it) of a plain run with these options.
      .def("run", [](model_file& f, const py::dict& options) {
        const elsim::command_line c = run_options(options);
        std::string error, notes;
        auto run = std::make_shared<elsim::kept_run>();
        interrupt_watch watch;
        {
          py::gil_scoped_release free;
          std::string refused;
          if (const int status = elsim::check_without_model(c, refused); status != 0)  // before any compile
            run->status = status, run->message = refused;
          else if (const elsim::model_entry* e = f.entry(c, error, notes))
            *run = elsim::run_kept(*e, c, [&](double) { watch.poll(); });
          else
            run->status = 1, run->message = error + "\n";
        }
        return py::make_tuple(notes, run, watch.interrupted());
      });

  // elsim's command line in this process: (status, standard output, standard error).
  m.def("command", [](const std::vector<std::string>& arguments) {
    std::string out, err;
    int status = 0;
    {
      py::gil_scoped_release free;
      status = elsim::run_command(arguments, out, err);
    }
    return py::make_tuple(status, py::bytes(out), py::bytes(err));
  });
  m.def("loader_info", [] { return elsim::loader_info(elsim::default_loader_settings()); });
  m.def("elgen_program", [] { return elsim::default_loader_settings().elgen; });
  m.def("version", [] {
    const char* v = elsim::simulator_build_facts().version;
    return std::string(v ? v : "");
  });
}
