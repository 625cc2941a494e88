"""elgen in Python: derive a model file's equations, check hand-derived ones, simulate, find
periodic orbits, sweep parameters and make worksheets, from a script or a notebook.

    import elgen
    m = elgen.Model("models/seated_swing.toml")
    m.derive()                      # the equations (GiNaC strings; .sympy() converts them)
    r = m.simulate(t_end=20, params={"l": 2.0})
    r.trajectory["theta"]           # a numpy array (a view: no copy)

Runs are elsim's, in this process: the same loader and cache of compiled model files (a model
file's first run compiles it, later ones load it), the same options, checks, results and
messages. Derivations, checks and worksheets are elgen's (the program, run without a shell).
"""

import csv as _csv
import html as _html
import io as _io
import json as _json
import math as _math
import numbers as _numbers
import os as _os
import subprocess as _subprocess
import sys as _sys
import tempfile as _tempfile

from . import _elgen

__all__ = ["Model", "Run", "Sweep", "Derivation", "Worksheet", "Error", "UsageError", "RunStopped", "RunInterrupted", "version"]


class Error(RuntimeError):
    """What elsim or elgen refused or could not do, with their message."""

    def __init__(self, message, status=1):
        super().__init__(message)
        self.status = status


class UsageError(Error, ValueError):
    """Options elsim refuses (its exit status 2): nothing ran."""

    def __init__(self, message):
        super().__init__(message, 2)


class RunStopped(Error):
    """A numerical failure stopped the run (elsim's exit status 3); `.run` is what was computed."""

    def __init__(self, message, run=None):
        super().__init__(message, 3)
        self.run = run


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C (a notebook's interrupt) during a run: `.run` is what was computed up to there."""

    def __init__(self, message, run):
        super().__init__(message)
        self.run = run


def version():
    """elgen's version."""
    return _elgen.version()


def _raise(status, message):
    message = message.strip()
    if status == 2:
        raise UsageError(message)
    if status == 3:
        raise RunStopped(message)
    raise Error(message, status)


def _number(name, value):
    """A value for elsim's name=value: the shortest text that reads back as the same double."""
    if isinstance(value, bool) or not isinstance(value, _numbers.Real):
        raise TypeError(f"{name}: expected a number, got {type(value).__name__}")
    if isinstance(value, _numbers.Integral):
        return str(int(value))  # as it would be typed (elsim reads it exactly when |value| < 2^53)
    return repr(float(value))


def _assignments(what, values):
    if values is None:
        return []
    if not isinstance(values, dict):
        raise TypeError(f"{what}: expected a dict of name -> number")
    out = []
    for name, value in values.items():
        if not isinstance(name, str):
            raise TypeError(f"{what}: names are strings, got {name!r}")
        out.append(f"{name}={_number(name, value)}")
    return out


def _run_options(t_start, t_end, rtol, atol, sample_dt, method, params, initial, max_events, zeno, slack,
                 poincare, sensitivity, sensitivity_to, specialize):
    o = {}
    for key, value in (("t_start", t_start), ("t_end", t_end), ("rtol", rtol), ("atol", atol),
                       ("sample_dt", sample_dt)):
        if value is not None:
            if isinstance(value, bool) or not isinstance(value, _numbers.Real):
                raise TypeError(f"{key}: expected a number, got {type(value).__name__}")
            o[key] = float(value)
    for key, value in (("method", method), ("zeno", zeno), ("slack", slack), ("poincare", poincare)):
        if value is not None:
            if not isinstance(value, str):
                raise TypeError(f"{key}: expected a string")
            o[key] = value
    if max_events is not None:
        if isinstance(max_events, bool) or not isinstance(max_events, _numbers.Integral):
            raise TypeError("max_events: expected an integer")
        max_events = int(max_events)
        if abs(max_events) >= 2 ** 63:
            raise UsageError(f"elsim: --max-events {max_events}: out of range")
        o["max_events"] = max_events
    o["params"] = _assignments("params", params)
    o["initial"] = _assignments("initial", initial)
    o["sensitivity"] = bool(sensitivity)
    o["specialize"] = bool(specialize)
    o["sensitivity_to"] = [sensitivity_to] if isinstance(sensitivity_to, str) else list(sensitivity_to or [])
    return o


def _is_loader_note(line):
    return line.startswith("elsim: compiling ") or (line.startswith("elsim: the cache entry ") and " is rebuilt: " in line)


def _notes(text):
    if text:
        _sys.stderr.write(text)


class Run:
    """A run's output: `.trajectory` (column name -> numpy array, views of one array `.array`:
    no copy), `.events` (a list of dicts), `.outcome` (completed, terminal, slack, zeno, ...),
    `.message` (why it ended, when not completed), `.stats` (steps, evaluations, energies)."""

    def __init__(self, kept):
        self._kept = kept
        self.columns = list(kept.columns)
        self.array = kept.rows  # rows x columns, row-major; owns nothing: kept alive by this run
        self.trajectory = {name: self.array[:, j] for j, name in enumerate(self.columns)}
        self.outcome = kept.outcome
        self.message = kept.outcome_message
        self.stats = kept.stats
        self.sensitivity_problem = kept.sensitivity_problem
        self._events = None

    @property
    def events(self):
        """The event log as elsim writes it (--events): one dict per event (index, time, event,
        energy_before, energy_after, the state after by name, before as <name>_before,
        zeno_impacts and zeno_remainder (None unless a Zeno point))."""
        if self._events is None:
            names = [c for c in self._kept.event_columns if c != "event"]
            values = self._kept.event_values
            out = []
            for k, label in enumerate(self._kept.event_labels):
                row = values[k]
                e = {"event": label}
                for j, name in enumerate(names):
                    v = float(row[j])
                    e[name] = None if _math.isnan(v) and name.startswith("zeno_") else v
                e["index"] = int(e["index"])
                if e["zeno_impacts"] is not None:
                    e["zeno_impacts"] = int(e["zeno_impacts"])
                out.append(e)
            self._events = out
        return self._events

    @property
    def event_array(self):
        """The event log's numbers (every column but `event`) as one numpy array."""
        return self._kept.event_values

    def __len__(self):
        return self.array.shape[0]

    def __getitem__(self, name):
        return self.trajectory[name]

    def write_csv(self, path):
        """The trajectory as elsim's --output writes it (the same bytes)."""
        self._kept.write_csv(_os.fspath(path))

    def write_events_csv(self, path):
        """The event log as elsim's --events writes it (the same bytes)."""
        self._kept.write_events_csv(_os.fspath(path))

    def __repr__(self):
        return f"<elgen.Run {self.outcome} at t = {self.stats['t_stop']:.6g}: {len(self)} rows, {len(self._kept.event_labels)} events>"


class Derivation(dict):
    """`elgen derive --format json` as a dict (L, equations, mass matrix, forcing, accelerations,
    momenta, energy, events with their jump maps, constraints: GiNaC strings), shown in a notebook
    by its LaTeX (`elgen derive --format latex`)."""

    def __init__(self, data, latex):
        super().__init__(data)
        self.latex = latex

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def _repr_latex_(self):
        # (without elgen's comment line, which a notebook's MathJax would show as text)
        return "\n".join(line for line in self.latex.splitlines() if not line.startswith("%"))

    def sympy(self):
        """The same with every expression a SymPy expression (needs SymPy)."""
        import sympy

        names = {}
        for k in ("coordinates", "controls"):
            for q in self.get(k, []):
                for s in (q, q + "_dot", q + "_ddot"):
                    names[s] = sympy.Symbol(s)
        for p in self.get("parameters", {}):
            names[p] = sympy.Symbol(p)
        names.setdefault("t", sympy.Symbol("t"))
        # GiNaC's names for what SymPy calls otherwise (a model's own names come first)
        for ginac, theirs in (("Pi", sympy.pi), ("step", sympy.Heaviside), ("csgn", sympy.sign),
                              ("abs", sympy.Abs), ("Euler", sympy.EulerGamma)):
            names.setdefault(ginac, theirs)

        def convert(v, key=None):
            if isinstance(v, str) and key not in ("name", "title", "direction", "relax", "if_text"):
                try:
                    return sympy.sympify(v.replace("^", "**"), locals=names)
                except (sympy.SympifyError, SyntaxError, TypeError):
                    return v
            if isinstance(v, list):
                return [convert(x, key) for x in v]
            if isinstance(v, dict):
                return {k: convert(x, k) for k, x in v.items()}
            return v

        skip = {"name", "title", "coordinates", "controls", "display", "energy_changes_because", "cyclic"}
        return {k: (v if k in skip else convert(v, k)) for k, v in self.items()}


class Worksheet:
    """A model's HTML worksheet (`elgen worksheet --format html`): `.html` the page (figures and
    KaTeX inlined, so it stands alone), `_repr_html_` shows it in a notebook with its animation."""

    def __init__(self, html):
        self.html = html

    def _repr_html_(self):
        return ('<iframe style="width: 100%; height: 800px; border: 1px solid #ccc" srcdoc="'
                + _html.escape(self.html, quote=True) + '"></iframe>')

    def save(self, path):
        with open(path, "w", encoding="utf-8") as f:
            f.write(self.html)


def _elgen_command(arguments, text=None):
    program = _elgen.elgen_program()
    p = _subprocess.run([program] + arguments, capture_output=True, input=text)
    return p.returncode, p.stdout.decode("utf-8", "replace"), p.stderr.decode("utf-8", "replace")


def _inline_page(directory, name):
    """The HTML page with its figures and KaTeX inlined (data: URIs, <style>, <script>)."""
    import base64
    import re

    with open(_os.path.join(directory, name + ".html"), encoding="utf-8") as f:
        page = f.read()

    def data_uri(path, kind):
        with open(path, "rb") as f:
            return f"data:{kind};base64," + base64.b64encode(f.read()).decode("ascii")

    def image(match):
        src = match.group(1)
        path = _os.path.join(directory, src)
        if "/" in src or not _os.path.isfile(path):
            return match.group(0)
        return f'<img src="{data_uri(path, "image/svg+xml" if src.endswith(".svg") else "image/png")}"'

    page = re.sub(r'<img src="([^"]+)"', image, page)
    katex = _os.path.join(directory, "katex")

    def stylesheet(match):
        path = _os.path.join(katex, "katex.min.css")
        if not _os.path.isfile(path):
            return match.group(0)
        with open(path, encoding="utf-8") as f:
            css = f.read()

        def font(m):
            p = _os.path.join(katex, m.group(1))
            return f"url({data_uri(p, 'font/woff2')})" if _os.path.isfile(p) and p.endswith(".woff2") else m.group(0)

        css = re.sub(r"url\((fonts/[^)]+)\)", font, css)
        return "<style>" + css + "</style>"

    def script(match):
        path = _os.path.join(katex, "katex.min.js")
        if not _os.path.isfile(path):
            return match.group(0)
        with open(path, encoding="utf-8") as f:
            return "<script>" + f.read().replace("</script", "<\\/script") + "</script>"

    page = re.sub(r'<link rel="stylesheet" href="katex/katex.min.css">', stylesheet, page)
    page = re.sub(r'<script src="katex/katex.min.js"></script>', script, page)
    return page


class Model:
    """A model file, loaded through elsim's loader (compiled and cached on its first use, as
    `elsim PATH.toml` does: one cache serves both).

    `.name`, `.title`, `.parameters` (name -> default), `.coordinates`, `.velocities`,
    `.controls` (name -> default), `.initial` (state name -> default), `.events` (dicts: name,
    direction, condition, effects), `.constraints`, `.outputs`."""

    def __init__(self, path):
        path = _os.fspath(path)
        self.path = path
        self._file = _elgen.ModelFile(path)
        facts = self._load({})
        info = _json.loads(facts["describe_json"])
        self.name = info["name"]
        self.title = info["title"]
        self.hash = info["hash"]
        self.parameters = dict(info["parameters"])
        self.coordinates = [c["name"] for c in info["coordinates"]]
        self.velocities = [c["velocity"] for c in info["coordinates"]]
        self.initial = {c["name"]: c["initial"] for c in info["coordinates"]}
        self.initial.update({c["velocity"]: c["initial_velocity"] for c in info["coordinates"]})
        self.controls = dict(info["controls"])
        self.events = info["events"]
        self.constraints = info["constraints"]
        self.outputs = info["outputs"]
        self.autonomous = facts["autonomous"]

    def _load(self, options):
        status, facts, notes = self._file.load(options)
        _notes(notes)
        if status != 0:
            _raise(status, facts)
        return facts

    def __repr__(self):
        return f"<elgen.Model {self.name}: {self.title} ({self.path})>"

    # ---- runs -------------------------------------------------------------------------------

    def simulate(self, t_end=None, rtol=None, atol=None, sample_dt=None, method=None, params=None, initial=None,
                 t_start=None, max_events=None, zeno=None, slack=None, poincare=None, sensitivity=False,
                 sensitivity_to=None, specialize=False):
        """A run, as `elsim PATH.toml --t-end ... --param name=value --initial name=value ...`
        with the same defaults (t_end 10, rtol = atol = 1e-10, sample_dt 0.01, dop853). Raises
        UsageError for options elsim refuses, RunStopped (with `.run`) for a numerical failure;
        a run that ends as modelled (terminal, slack, ...) is returned with its `.outcome`.
        The GIL is released while it runs."""
        options = _run_options(t_start, t_end, rtol, atol, sample_dt, method, params, initial, max_events, zeno,
                               slack, poincare, sensitivity, sensitivity_to, specialize)
        notes, kept, interrupted = self._file.run(options)
        _notes(notes)
        if interrupted:
            run = Run(kept)
            t = float(run.array[-1, 0]) if len(run) else float("nan")
            run.outcome, run.message = "interrupted", f"interrupted at t = {t:.10g}"
            run.stats = dict(run.stats, t_stop=t, rows=len(run), events=len(kept.event_labels))
            raise RunInterrupted(f"the run was interrupted at t = {t:.10g} (the run up to there is in .run)", run)
        if kept.status == 0:
            return Run(kept)
        if kept.status == 3 and kept.columns:
            raise RunStopped(kept.message.strip(), Run(kept))
        _raise(kept.status, kept.message)

    def _command(self, arguments):
        status, out, err = _elgen.command([self.path] + arguments)
        err = err.decode("utf-8", "replace")
        # The loader's notes (a model file compiled, a cache entry rebuilt) are said, not raised.
        notes = "".join(line for line in err.splitlines(True) if _is_loader_note(line))
        _notes(notes)
        err = "".join(line for line in err.splitlines(True) if not _is_loader_note(line))
        return status, out.decode("utf-8", "replace"), err

    @staticmethod
    def _common(params, initial, t_end, rtol, atol, method):
        a = []
        for x in _assignments("params", params):
            a += ["--param", x]
        for x in _assignments("initial", initial):
            a += ["--initial", x]
        for flag, v in (("--t-end", t_end), ("--rtol", rtol), ("--atol", atol)):
            if v is not None:
                a += [flag, repr(float(v))]
        if method is not None:
            a += ["--method", str(method)]
        return a

    def periodic_orbit(self, event, returns=None, period=None, params=None, initial=None, t_end=None, rtol=None,
                       atol=None, method=None):
        """A periodic orbit through `event`'s section (`elsim PATH --periodic-orbit EVENT`): its
        period, section state, multipliers, eigenvectors and stability, as a dict. Seeded from a
        plain run's settled section points when no `initial` is given."""
        a = ["--periodic-orbit", str(event)] + self._common(params, initial, t_end, rtol, atol, method)
        if returns is not None:
            a += ["--returns", str(int(returns))]
        if period is not None:
            a += ["--period", repr(float(period))]
        status, out, err = self._command(a)
        _notes_only(err, status)
        if status != 0:
            _raise(status, err)
        return _json.loads(out)

    def branch(self, event, name, start, stop, returns=None, period=None, step=None, switch=False,
               period_scales=None, params=None, initial=None, rtol=None, atol=None, method=None):
        """The branch of periodic orbits through `event`'s section as parameter (or control) `name`
        goes from `start` to `stop` (`elsim --periodic-orbit EVENT --continue NAME=FROM:TO`):
        a dict with `points` (column -> numpy array: name, period, state, multipliers, stable,
        label), `sections` (every point's returns to the section, as --section-points writes
        them: name, point, return, time, state, stable; a doubled branch has two per point: a
        bifurcation diagram) and `bifurcations` (elsim's JSON)."""
        import numpy

        with _tempfile.TemporaryDirectory(prefix="elgen-") as d:
            out_csv, sections_csv = _os.path.join(d, "branch.csv"), _os.path.join(d, "sections.csv")
            a = ["--periodic-orbit", str(event), "--continue", f"{name}={_number(name, start)}:{_number(name, stop)}",
                 "--output", out_csv, "--section-points", sections_csv] + self._common(params, initial, None, rtol,
                                                                                       atol, method)
            if returns is not None:
                a += ["--returns", str(int(returns))]
            if period is not None:
                a += ["--period", repr(float(period))]
            if step is not None:
                a += ["--step", repr(float(step))]
            if switch:
                a += ["--switch"]
            if period_scales is not None:
                a += ["--period-scales", str(period_scales)]
            status, out, err = self._command(a)
            _notes_only(err, status)
            if status not in (0, 3) or not _os.path.exists(out_csv):
                _raise(status, err)
            result = _json.loads(out) if out.strip() else {}
            result["points"] = _read_csv_columns(out_csv, numpy)
            result["sections"] = _read_csv_columns(sections_csv, numpy) if _os.path.exists(sections_csv) else {}
            if status == 3:
                result["stopped"] = err.strip()
            return result

    def sweep(self, axes, threads=None, poincare=None, params=None, initial=None, t_end=None, rtol=None, atol=None,
              method=None):
        """A grid of runs (`elsim PATH --sweep NAME=FROM:TO:COUNT ...`): `axes` maps a parameter
        or initial value to (from, to, count); runs on `threads` threads (default: all cores).
        Returns a Sweep: `.axes` (swept name -> values), `.columns` (column -> each run's last row
        (or every section row with `poincare`)), `.outcome`, `.events`, one entry per row; a run's
        numerical failure is its row's outcome."""
        import numpy

        if not isinstance(axes, dict) or not axes:
            raise ValueError("sweep: axes maps each swept name to (from, to, count); none given")
        with _tempfile.TemporaryDirectory(prefix="elgen-") as d:
            out_csv = _os.path.join(d, "sweep.csv")
            a = ["--output", out_csv] + self._common(params, initial, t_end, rtol, atol, method)
            for name, (lo, hi, count) in axes.items():
                a += ["--sweep", f"{name}={_number(name, lo)}:{_number(name, hi)}:{int(count)}"]
            if threads is not None:
                a += ["--threads", str(int(threads))]
            if poincare is not None:
                a += ["--poincare", str(poincare)]
            status, out, err = self._command(a)
            if status not in (0, 3) or not _os.path.exists(out_csv):
                _raise(status, err)
            return Sweep(out_csv, len(axes), numpy, err.strip() if status == 3 else "")

    # ---- elgen: derivations, checks, worksheets ------------------------------------------------

    def _from_bytes(self, command):
        """elgen's arguments for `command` on the bytes this Model read (given on standard input
        under the file's name)."""
        return [command, "-", "--stdin-name", self.path]

    def derive(self):
        """The derivation (`elgen derive PATH --format json`), shown in a notebook as LaTeX."""
        status, out, err = _elgen_command(self._from_bytes("derive") + ["--format", "json"], self._file.bytes)
        if status != 0:
            _raise(1, err)
        status, latex, err = _elgen_command(self._from_bytes("derive") + ["--format", "latex"], self._file.bytes)
        if status != 0:
            _raise(1, err)
        return Derivation(_json.loads(out), latex)

    def check(self, expect=None):
        """The model's [[expect]] entries against the derivation (`elgen check PATH --format
        json`): a list of dicts (source, what, value, status, verdict, ...). `expect` adds entries
        of your own (dicts with the [[expect]] keys, e.g. {"what": "euler_lagrange", "coordinate":
        "theta", "value": "..."}), checked as if the model file had them."""
        arguments = self._from_bytes("check") + ["--format", "json"]
        if not expect:
            return self._check(arguments, self._file.bytes)
        try:
            text = self._file.bytes.decode("utf-8")
        except UnicodeDecodeError as e:
            raise Error(f"{self.path}: the model file is not UTF-8 text ({e.reason} at byte {e.start})") from None
        extra = "".join(_expect_table(e) for e in expect)
        # The model file's text with the entries after it, read by elgen from its standard input
        # under the file's name (messages and locations name the file; appended lines follow it).
        added = text + ("" if text.endswith("\n") else "\n") + extra
        return self._check(arguments, added.encode("utf-8"))

    @staticmethod
    def _check(arguments, text=None):
        status, out, err = _elgen_command(arguments, text)
        if status not in (0, 1) or not out.strip().startswith("["):
            _raise(1, err or out)
        return _json.loads(out)

    def worksheet(self, experiments=True):
        """The model's HTML worksheet (`elgen worksheet PATH --format html`), standing alone. (Its
        experiments run the file as it is now.)"""
        with _tempfile.TemporaryDirectory(prefix="elgen-") as d:
            a = ["worksheet", self.path, "--output-dir", d, "--format", "html"]
            if not experiments:
                a.append("--no-experiments")
            status, out, err = _elgen_command(a)
            if status != 0:
                _raise(1, err or out)
            return Worksheet(_inline_page(d, self.name))


class Sweep:
    """A sweep's rows (elsim --sweep's CSV): `.axes` (each swept name -> its value per row),
    `.columns` (the run's columns -> values per row), `.outcome` (per row), `.events` (per row),
    `.failed` (elsim's message when some run stopped on a numerical failure, else empty)."""

    def __init__(self, path, n_axes, numpy, failed):
        with open(path, newline="") as f:
            rows = list(_csv.reader(f))
        header, body = rows[0], rows[1:]
        column = lambda j: [r[j] for r in body]
        self.axes = {header[j]: numpy.array([float(x) for x in column(j)]) for j in range(n_axes)}
        self.columns = {header[j]: numpy.array([float(x) for x in column(j)])
                        for j in range(n_axes, len(header) - 2)}
        self.outcome = column(len(header) - 2)
        self.events = numpy.array([int(x) for x in column(len(header) - 1)])
        self.failed = failed

    def __len__(self):
        return len(self.outcome)

    def __repr__(self):
        return f"<elgen.Sweep of {', '.join(self.axes)}: {len(self)} rows>"


def _notes_only(err, status):
    if status == 0 and err:
        _sys.stderr.write(err)


def _toml_string(s):
    """A TOML basic string of s (every character that needs it escaped)."""
    out = ['"']
    for ch in str(s):
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append("\\u%04x" % ord(ch))
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _expect_table(entry):
    if not isinstance(entry, dict):
        raise TypeError("expect: each entry is a dict of [[expect]] keys")
    lines = ["", "[[expect]]"]
    for key, value in entry.items():
        if not isinstance(key, str) or not key.replace("_", "").isalnum():
            raise ValueError(f"expect: {key!r} is not an [[expect]] key")
        if isinstance(value, bool):
            lines.append(f"{key} = {'true' if value else 'false'}")
        elif isinstance(value, (int, float)):
            lines.append(f"{key} = {repr(float(value)) if isinstance(value, float) else value}")
        else:
            lines.append(f"{key} = {_toml_string(value)}")
    return "\n".join(lines) + "\n"


def _read_csv_columns(path, numpy):
    with open(path, newline="") as f:
        rows = list(_csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    columns = {}
    for j, name in enumerate(header):
        cells = [r[j] if j < len(r) else "" for r in body]
        try:
            columns[name] = numpy.array([float(c) if c != "" else float("nan") for c in cells])
        except ValueError:
            columns[name] = numpy.array(cells, dtype=object)
    return columns
