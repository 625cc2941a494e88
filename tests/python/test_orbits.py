# periodic_orbit() and sweep(): elsim's answers for the same options, as Python objects.
import csv
import json

import numpy
import pytest

import elgen
from conftest import elsim, model_path


def test_a_periodic_orbit_is_elsims_json():
    _, out, _ = elsim(model_path("vibrating_table"), "--periodic-orbit", "table", "--period", "0.6283185307179586")
    mine = elgen.Model(model_path("vibrating_table")).periodic_orbit("table", period=0.6283185307179586)
    assert mine == json.loads(out)
    assert mine["stable"] in (True, False) and len(mine["multipliers"]) == 2


def test_a_sweep_is_elsims_csv(tmp_path):
    out = tmp_path / "sweep.csv"
    elsim(model_path("bouncing_ball"), "--sweep", "z=0.5:2:4", "--t-end", "3", "--threads", "2", "--output", out)
    mine = elgen.Model(model_path("bouncing_ball")).sweep({"z": (0.5, 2, 4)}, t_end=3, threads=2)
    with open(out) as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert header == list(mine.axes) + list(mine.columns) + ["outcome", "events"]
    assert list(mine.axes["z"]) == [0.5, 1.0, 1.5, 2.0] and len(mine) == 4
    for k, row in enumerate(rows[1:]):
        mine_row = [mine.axes["z"][k]] + [mine.columns[c][k] for c in header[1:-2]]
        assert [float(x) for x in row[:-2]] == mine_row
        assert row[-2] == mine.outcome[k] == "completed" and int(row[-1]) == mine.events[k]
    # a run's final height is not its start: the two z's are told apart
    assert not numpy.array_equal(mine.axes["z"], mine.columns["z"])
    with pytest.raises(ValueError):
        elgen.Model(model_path("bouncing_ball")).sweep({})
    with pytest.raises(elgen.UsageError, match="'zz' is neither a parameter nor an initial value"):
        elgen.Model(model_path("bouncing_ball")).sweep({"zz": (0, 1, 3)})


def test_a_run_with_its_state_transition_matrix_has_elsims_bytes(tmp_path):
    # The linearized entry (the orbit's): the phi columns through the table's impacts.
    path = model_path("vibrating_table")
    a = tmp_path / "elsim.csv"
    elsim(path, "--t-end", "2", "--sensitivity", "--output", a)
    r = elgen.Model(path).simulate(t_end=2, sensitivity=True)
    b = tmp_path / "module.csv"
    r.write_csv(b)
    assert a.read_bytes() == b.read_bytes()
    assert "phi:y:y_dot" in r.columns and r.sensitivity_problem == ""
    assert len(r.events) > 0 and numpy.isfinite(r.trajectory["phi:y:y_dot"]).all()
