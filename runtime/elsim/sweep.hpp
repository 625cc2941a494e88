#pragma once
// `elsim MODEL --sweep NAME=FROM:TO:COUNT [--sweep ...] [--threads N]`: the product grid of the
// swept values (the first --sweep varies slowest), one run per point on a pool of threads, rows
// written in grid order whatever the threads' timing (each run is a single run: the same bytes).

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "elsim_model.hpp"

namespace elsim {

struct sweep_axis {
  std::string name;
  std::size_t index = 0;  // into the parameters, or into state then controls
  bool parameter = true;
  double from = 0, to = 0;
  std::size_t count = 1;
  double value(std::size_t i) const {
    return count == 1 ? from : from + (to - from) * static_cast<double>(i) / static_cast<double>(count - 1);
  }
};

// A finite number written whole (no trailing text, not out of range), as every option takes it.
inline bool parse_number(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(text.c_str(), &end);
  return end && *end == '\0' && errno == 0 && std::isfinite(value);
}

// "NAME=FROM:TO:COUNT" against the model's names; throws std::invalid_argument with the reason.
inline sweep_axis parse_sweep(const std::string& text, const model_entry& m) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw std::invalid_argument("expected NAME=FROM:TO:COUNT");
  sweep_axis a;
  a.name = text.substr(0, eq);
  std::vector<std::string> fields;
  std::string rest = text.substr(eq + 1);
  for (std::size_t start = 0;;) {
    const auto colon = rest.find(':', start);
    fields.push_back(rest.substr(start, colon == std::string::npos ? std::string::npos : colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  if (fields.size() != 3) throw std::invalid_argument("expected NAME=FROM:TO:COUNT");
  double count = 0;
  if (!parse_number(fields[0], a.from) || !parse_number(fields[1], a.to))
    throw std::invalid_argument("FROM and TO must be finite numbers");
  if (!parse_number(fields[2], count) || count < 1 || count != std::floor(count) || count > 1e7)
    throw std::invalid_argument("COUNT must be a whole number from 1 to 10^7");
  a.count = static_cast<std::size_t>(count);
  std::vector<std::string> state = m.coordinates;
  state.insert(state.end(), m.velocities.begin(), m.velocities.end());
  state.insert(state.end(), m.controls.begin(), m.controls.end());
  for (std::size_t i = 0; i < m.parameters.size(); ++i)
    if (m.parameters[i] == a.name) {
      a.index = i;
      return a;
    }
  for (std::size_t i = 0; i < state.size(); ++i)
    if (state[i] == a.name) {
      a.index = i;
      a.parameter = false;
      return a;
    }
  throw std::invalid_argument("'" + a.name + "' is neither a parameter nor an initial value of model '" + m.name + "'");
}

// The grid point `k` (first axis slowest) applied to a copy of `base`.
inline run_request grid_request(const run_request& base, const std::vector<sweep_axis>& axes, std::size_t k,
                                std::vector<double>& values) {
  run_request r = base;
  values.assign(axes.size(), 0.0);
  for (std::size_t a = axes.size(); a-- > 0;) {
    const std::size_t i = k % axes[a].count;
    k /= axes[a].count;
    values[a] = axes[a].value(i);
    const sweep_axis& x = axes[a];
    if (x.parameter)
      r.parameters[x.index] = values[a];
    else if (x.index < r.state.size())
      r.state[x.index] = values[a];
    else
      r.controls[x.index - r.state.size()] = values[a];
  }
  return r;
}

struct sweep_point {
  std::vector<double> values, rows;
  std::string outcome, message;
  std::size_t events = 0;
  bool failed = false;  // a numerical failure (exit status 3 for single runs)
};

// Runs the grid points `which` on `threads` threads (points[i] is point which[i]); `done` is
// called from the workers after each point (it must be thread-safe).
inline std::vector<sweep_point> run_grid(const model_entry& m, const run_request& base,
                                         const std::vector<sweep_axis>& axes, const std::vector<std::size_t>& which,
                                         unsigned threads, std::vector<std::string>& columns,
                                         const std::function<void()>& done) {
  std::vector<sweep_point> points(which.size());
  std::vector<std::vector<std::string>> names(std::max(1u, threads));
  std::atomic<std::size_t> next{0};
  auto worker = [&](unsigned w) {
    for (std::size_t i; (i = next++) < which.size();) {
      sweep_point& p = points[i];
      run_request r = grid_request(base, axes, which[i], p.values);
      r.capture = &p.rows;
      r.capture_columns = &names[w];
      r.progress = nullptr;
      try {
        const run_summary s = r.slack_follow ? m.run_following(r) : m.run(r);
        p.outcome = elgen::runtime::outcome_name(s.result.status);
        p.message = s.result.message;
        p.events = s.events;
        p.failed = !elgen::runtime::ended_as_modelled(s.result.status);
      } catch (const std::exception& e) {
        p.outcome = "error";
        p.message = e.what();
        p.failed = true;
      }
      if (done) done();
    }
  };
  std::vector<std::thread> pool;
  for (unsigned w = 1; w < threads; ++w) pool.emplace_back(worker, w);
  worker(0);
  for (auto& t : pool) t.join();
  for (const auto& n : names)
    if (!n.empty()) columns = n;
  return points;
}

// A point as bytes (MPI ranks send theirs to rank 0) and back.
inline void pack(const sweep_point& p, std::vector<char>& out) {
  auto put = [&](const void* data, std::size_t n) {
    const char* c = static_cast<const char*>(data);
    out.insert(out.end(), c, c + n);
  };
  auto put_size = [&](std::size_t n) { put(&n, sizeof n); };
  put_size(p.values.size());
  put(p.values.data(), p.values.size() * sizeof(double));
  put_size(p.rows.size());
  put(p.rows.data(), p.rows.size() * sizeof(double));
  put_size(p.outcome.size());
  put(p.outcome.data(), p.outcome.size());
  put_size(p.message.size());
  put(p.message.data(), p.message.size());
  put_size(p.events);
  put_size(p.failed ? 1 : 0);
}

inline sweep_point unpack(const char*& at) {
  auto get = [&](void* data, std::size_t n) {
    std::memcpy(data, at, n);
    at += n;
  };
  auto get_size = [&] {
    std::size_t n = 0;
    get(&n, sizeof n);
    return n;
  };
  sweep_point p;
  p.values.resize(get_size());
  get(p.values.data(), p.values.size() * sizeof(double));
  p.rows.resize(get_size());
  get(p.rows.data(), p.rows.size() * sizeof(double));
  p.outcome.resize(get_size());
  get(p.outcome.data(), p.outcome.size());
  p.message.resize(get_size());
  get(p.message.data(), p.message.size());
  p.events = get_size();
  p.failed = get_size() != 0;
  return p;
}

// The rows of the sweep's CSV: the swept values, then the run's row (the last one, or each
// section row), then outcome and events (not for sections).
inline void write_sweep(std::FILE* out, const std::vector<sweep_axis>& axes, const std::vector<std::string>& columns,
                        const std::vector<sweep_point>& points, bool section, bool header) {
  if (header) {
    for (const auto& a : axes) std::fprintf(out, "%s,", a.name.c_str());
    for (std::size_t i = 0; i < columns.size(); ++i) std::fprintf(out, "%s%s", i ? "," : "", columns[i].c_str());
    if (!section) std::fputs(",outcome,events", out);
    std::fputc('\n', out);
  }
  const std::size_t width = columns.size();
  for (const auto& p : points) {
    auto prefix = [&] {
      for (double v : p.values) std::fprintf(out, "%s,", number_text(v).c_str());
    };
    auto row = [&](std::size_t at) {
      for (std::size_t i = 0; i < width; ++i)
        std::fprintf(out, "%s%s", i ? "," : "", number_text(p.rows[at + i]).c_str());
    };
    if (section) {
      for (std::size_t at = 0; width > 0 && at + width <= p.rows.size(); at += width) {
        prefix();
        row(at);
        std::fputc('\n', out);
      }
    } else {
      prefix();
      if (p.rows.size() >= width)
        row(0);
      else
        for (std::size_t i = 0; i < width; ++i) std::fprintf(out, "%snan", i ? "," : "");
      std::fprintf(out, ",%s,%zu\n", p.outcome.c_str(), p.events);
    }
  }
}

}  // namespace elsim
