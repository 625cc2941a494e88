# branch(): elsim's branch of periodic orbits for the same options (its own cache entry: the
# continuation is compiled only when asked).
import csv
import json

import numpy

import elgen
from conftest import elsim, model_path


def test_a_branch_is_elsims_branch(tmp_path):
    out = tmp_path / "branch.csv"
    args = ["--periodic-orbit", "table", "--period", "0.6283185307179586", "--continue", "A=0.12:0.14"]
    _, summary, _ = elsim(model_path("vibrating_table"), *args, "--output", out)
    mine = elgen.Model(model_path("vibrating_table")).branch("table", "A", 0.12, 0.14, period=0.6283185307179586)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert mine["bifurcations"] == json.loads(summary)["bifurcations"]
    assert len(mine["points"]["A"]) == len(rows)
    assert numpy.array_equal(mine["points"]["A"], [float(r["A"]) for r in rows])


def test_a_doubled_branchs_section_points_are_elsims(tmp_path):
    out, sections = tmp_path / "branch.csv", tmp_path / "sections.csv"
    args = ["--periodic-orbit", "table", "--period", "0.6283185307179586", "--continue", "A=0.12:0.16", "--switch"]
    elsim(model_path("vibrating_table"), *args, "--output", out, "--section-points", sections)
    mine = elgen.Model(model_path("vibrating_table")).branch("table", "A", 0.12, 0.16, period=0.6283185307179586,
                                                             switch=True)
    with open(sections) as f:
        rows = list(csv.DictReader(f))
    s = mine["sections"]
    assert list(s) == list(rows[0]) and len(s["A"]) == len(rows)
    for column in ("A", "point", "return", "time", "y", "y_dot", "stable"):
        assert numpy.array_equal(s[column], [float(r[column]) for r in rows])
    assert s["return"].max() == 2  # the doubled orbits return twice
