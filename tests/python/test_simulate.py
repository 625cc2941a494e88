# simulate(): the same bytes as elsim's --output and --events for the same options, on hybrid
# models at several tolerances and from random starts; the arrays are views, not copies.
import csv
import os
import signal
import random
import threading
import time

import numpy
import pytest

import elgen
from conftest import elsim, model_path, read_bytes

# (model, elsim's options, simulate's keywords): the same run said twice.
CASES = [
    ("seated_swing", ["--t-end", "12", "--param", "l=2.1"], dict(t_end=12, params={"l": 2.1})),
    ("seated_swing", ["--t-end", "6", "--rtol", "1e-6", "--atol", "1e-6", "--method", "dopri5"],
     dict(t_end=6, rtol=1e-6, atol=1e-6, method="dopri5")),
    ("bouncing_ball", ["--t-end", "8", "--sample-dt", "0"], dict(t_end=8, sample_dt=0)),
    ("bouncing_ball", ["--t-end", "20", "--rtol", "1e-13", "--atol", "1e-13"], dict(t_end=20, rtol=1e-13, atol=1e-13)),
    ("double_pendulum_wall", ["--t-end", "5", "--initial", "theta1=0.7", "--sample-dt", "0.05"],
     dict(t_end=5, initial={"theta1": 0.7}, sample_dt=0.05)),
    ("bouncing_ball", ["--t-end", "30", "--poincare", "floor"], dict(t_end=30, poincare="floor")),
]


def same_run_files(tmp_path, name, arguments, keywords):
    a, ae = tmp_path / "elsim.csv", tmp_path / "elsim_events.csv"
    elsim(model_path(name), *arguments, "--output", a, "--events", ae)
    r = elgen.Model(model_path(name)).simulate(**keywords)
    b, be = tmp_path / "module.csv", tmp_path / "module_events.csv"
    r.write_csv(b)
    r.write_events_csv(be)
    return r, (a, b), (ae, be)


@pytest.mark.parametrize("name,arguments,keywords", CASES)
def test_a_run_has_elsims_bytes(tmp_path, name, arguments, keywords):
    r, (a, b), (ae, be) = same_run_files(tmp_path, name, arguments, keywords)
    assert read_bytes(a) == read_bytes(b)
    assert read_bytes(ae) == read_bytes(be)
    # and the arrays hold exactly the numbers the CSV spells (shortest round-trip text)
    with open(a) as f:
        rows = list(csv.reader(f))
    assert rows[0] == r.columns
    table = numpy.array([[float(x) for x in row] for row in rows[1:]])
    assert table.shape == r.array.shape
    assert numpy.array_equal(table, r.array, equal_nan=True)
    with open(ae) as f:
        events = list(csv.DictReader(f))
    assert len(events) == len(r.events)
    for e, k in zip(events, r.events):
        assert e["event"] == k["event"] and float(e["time"]) == k["time"]
        assert all(float(e[c]) == k[c] for c in e if c not in ("event", "zeno_impacts", "zeno_remainder"))


@pytest.mark.parametrize("seed", range(4))
def test_random_starts_and_tolerances_agree_with_elsim(tmp_path, seed):
    rng = random.Random(seed)
    rtol = 10.0 ** -rng.randint(6, 13)
    theta, theta_dot = rng.uniform(-1.2, 1.2), rng.uniform(-1, 1)
    arguments = ["--t-end", "9", "--rtol", repr(rtol), "--atol", repr(rtol), "--initial", f"theta={theta!r}",
                 "--initial", f"theta_dot={theta_dot!r}"]
    keywords = dict(t_end=9, rtol=rtol, atol=rtol, initial={"theta": theta, "theta_dot": theta_dot})
    r, (a, b), (ae, be) = same_run_files(tmp_path, "seated_swing", arguments, keywords)
    assert read_bytes(a) == read_bytes(b) and read_bytes(ae) == read_bytes(be)
    assert r.stats["t_stop"] > 0


def test_the_trajectory_is_a_view_of_the_runs_memory():
    r = elgen.Model(model_path("seated_swing")).simulate(t_end=3)
    assert not r.array.flags.owndata  # the run's own buffer, handed to numpy
    for name in r.columns:
        column = r.trajectory[name]
        assert numpy.shares_memory(column, r.array)
    assert r.trajectory["time"][0] == 0 and r.trajectory["time"][-1] == 3
    assert len(r) == 301 and r["theta"] is r.trajectory["theta"]
    kept = r.trajectory["theta"]
    del r  # the arrays keep the run's memory alive
    assert numpy.isfinite(kept).all() and kept[0] == 0.3


def test_runs_on_threads_equal_the_same_runs_in_turn():
    m = elgen.Model(model_path("bouncing_ball"))
    lengths = [1.0, 1.5, 2.0, 2.5]
    serial = [m.simulate(t_end=6, initial={"z": h}).array for h in lengths]
    parallel = [None] * len(lengths)

    def run(k):
        parallel[k] = m.simulate(t_end=6, initial={"z": lengths[k]}).array

    threads = [threading.Thread(target=run, args=(k,)) for k in range(len(lengths))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(serial, parallel):
        assert numpy.array_equal(a, b)


def test_python_goes_on_while_a_run_goes():
    # The GIL is released during a run: the main thread's loop goes on inside the run's interval
    # (with the lock held it could not run at all between the run's start and end).
    m = elgen.Model(model_path("double_pendulum_wall"))
    m.simulate(t_end=0.01)  # loaded
    span = {}

    def run():
        span["start"] = time.perf_counter()
        m.simulate(t_end=2000, sample_dt=0)  # about half a second: room for a busy machine
        span["end"] = time.perf_counter()

    worker = threading.Thread(target=run)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
    worker.join()
    start, end = span["start"], span["end"]
    third = (end - start) / 3
    inside = [t for t in ticks if start + third < t < end - third]
    assert len(inside) > 100, f"{len(inside)} ticks in the middle third of a {end - start:.3f} s run"


def test_ctrl_c_interrupts_a_run_and_keeps_what_it_computed():
    m = elgen.Model(model_path("double_pendulum_wall"))
    m.simulate(t_end=0.01)  # loaded
    timer = threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(elgen.RunInterrupted) as raised:
            m.simulate(t_end=1e5, sample_dt=0)  # minutes, were it not interrupted
    finally:
        timer.cancel()
    run = raised.value.run
    assert isinstance(raised.value, KeyboardInterrupt)
    assert run.outcome == "interrupted" and 0 < run.stats["t_stop"] < 1e5
    assert len(run) > 10 and run.trajectory["time"][-1] == run.stats["t_stop"]
    assert numpy.isfinite(run.array).all()


@pytest.mark.parametrize("name", ["seated_swing", "vibrating_table", "double_pendulum_wall", "standing_swing"])
def test_a_models_facts_are_elsims_description(name):
    import json

    _, out, _ = elsim(model_path(name), "--describe", "--format", "json")
    d = json.loads(out)
    m = elgen.Model(model_path(name))
    assert (m.name, m.title, m.hash) == (d["name"], d["title"], d["hash"])
    assert m.parameters == d["parameters"] and m.controls == d["controls"]
    assert m.coordinates == [c["name"] for c in d["coordinates"]]
    assert m.velocities == [c["velocity"] for c in d["coordinates"]]
    assert [m.initial[c["name"]] for c in d["coordinates"]] == [c["initial"] for c in d["coordinates"]]
    assert m.events == d["events"] and m.constraints == d["constraints"] and m.outputs == d["outputs"]
    assert m.name == name and len(m.events) > 0


def test_a_model_is_the_file_as_it_was_read(tmp_path):
    # Edited after Model() read it, the file's new text is seen by none of the Model's entries,
    # derivations or checks (each would else describe a different model from the facts).
    path = tmp_path / "bouncing_ball.toml"
    text = open(model_path("bouncing_ball")).read()
    path.write_text(text)
    m = elgen.Model(path)
    before = m.simulate(t_end=3).array
    assert "e = 0.8" in text or "e =" in text
    path.write_text(text.replace("[parameters]", "[parameters]\nk_extra = 1.0", 1))
    later = m.simulate(t_end=3, method="dopri5")  # another entry, loaded after the edit
    assert "k_extra" not in m.derive()["parameters"]
    assert numpy.array_equal(m.simulate(t_end=3).array, before)
    assert later.columns == m.simulate(t_end=3).columns
    assert "k_extra" in elgen.Model(path).parameters  # a new Model reads the new text


def test_two_versions_of_one_model_run_side_by_side(tmp_path):
    # The same name, different dynamics (gravity doubled in the copy): each Model runs its own, and
    # the copy's run has elsim's bytes for the copy.
    copy = tmp_path / "bouncing_ball.toml"
    text = open(model_path("bouncing_ball")).read()
    assert "- m*g*z" in text
    copy.write_text(text.replace("- m*g*z", "- 2*m*g*z"))
    shipped, doubled = elgen.Model(model_path("bouncing_ball")), elgen.Model(copy)
    for _ in range(2):
        a, b = shipped.simulate(t_end=0.3), doubled.simulate(t_end=0.3)
        assert a.trajectory["z"][-1] == pytest.approx(1 - 9.8 * 0.09 / 2, rel=1e-9)
        assert b.trajectory["z"][-1] == pytest.approx(1 - 9.8 * 0.09, rel=1e-9)
    out = tmp_path / "elsim.csv"
    elsim(copy, "--t-end", "0.3", "--output", out)
    mine = tmp_path / "mine.csv"
    b.write_csv(mine)
    assert read_bytes(out) == read_bytes(mine)
