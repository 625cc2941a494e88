# Bad options and failing runs: the exceptions carry elsim's messages for the same options; a
# numerical failure keeps what was computed; bad Python values are refused before elsim sees them.
import math
import re

import pytest

import elgen
from conftest import elsim, model_path

# (elsim's options, simulate's keywords): refused by both alike.
REFUSED = [
    (["--param", "ll=2"], dict(params={"ll": 2})),
    (["--initial", "tehta=0.1"], dict(initial={"tehta": 0.1})),
    (["--param", "l=nan"], dict(params={"l": math.nan})),
    (["--t-end", "inf"], dict(t_end=math.inf)),
    (["--rtol", "0"], dict(rtol=0)),
    (["--rtol", "-1e-8"], dict(rtol=-1e-8)),
    (["--sample-dt", "1e-9", "--t-end", "1000"], dict(sample_dt=1e-9, t_end=1000)),
    (["--poincare", "nope"], dict(poincare="nope")),
    (["--method", "euler"], dict(method="euler")),
    (["--max-events", "0"], dict(max_events=0)),
    (["--sensitivity-to", "nope"], dict(sensitivity_to=["nope"])),
    (["--zeno", "never"], dict(zeno="never")),
    (["--slack", "loose"], dict(slack="loose")),
]


@pytest.mark.parametrize("arguments,keywords", REFUSED)
def test_refused_options_raise_elsims_message(arguments, keywords):
    t_end = [] if "--t-end" in arguments else ["--t-end", "1"]
    status, _, err = elsim(model_path("seated_swing"), *t_end, *arguments, check=False)
    m = elgen.Model(model_path("seated_swing"))
    with pytest.raises(elgen.Error) as raised:
        m.simulate(**{"t_end": 1, **keywords})
    assert status in (1, 2)
    assert raised.value.status == status
    # (the command line's hint about --help is not the module's)
    assert str(raised.value) == err.replace("\nRun with --help for more information.", "").strip()
    if status == 2:
        assert isinstance(raised.value, elgen.UsageError) and isinstance(raised.value, ValueError)


def test_a_numerical_failure_raises_with_the_run_so_far():
    # More events than allowed: elsim stops with exit status 3 and keeps its output.
    status, _, err = elsim(model_path("bouncing_ball"), "--t-end", "5", "--max-events", "3", check=False)
    assert status == 3
    m = elgen.Model(model_path("bouncing_ball"))
    with pytest.raises(elgen.RunStopped) as raised:
        m.simulate(t_end=5, max_events=3)
    assert str(raised.value) in err  # elsim's message (its summary line apart)
    run = raised.value.run
    assert run is not None and len(run) > 1 and len(run.events) == 3
    assert run.trajectory["time"][-1] < 5


def test_a_run_that_ends_as_modelled_is_returned_with_its_outcome():
    # The seated swing's rope goes slack when it swings over the top: outcome slack, not an error.
    status, _, err = elsim(model_path("seated_swing"), "--t-end", "10", "--initial", "theta_dot=4", check=False)
    r = elgen.Model(model_path("seated_swing")).simulate(t_end=10, initial={"theta_dot": 4})
    assert status == 0
    assert r.outcome == "slack" and r.message and r.message in err
    assert r.trajectory["time"][-1] < 10


def test_bad_python_values_are_refused():
    m = elgen.Model(model_path("seated_swing"))
    with pytest.raises(TypeError):
        m.simulate(params={"l": "2"})
    with pytest.raises(TypeError):
        m.simulate(params={"l": True})
    with pytest.raises(TypeError):
        m.simulate(t_end="5")
    with pytest.raises(TypeError):
        m.simulate(params=[("l", 2)])


def test_numpy_numbers_are_numbers():
    import numpy

    m = elgen.Model(model_path("seated_swing"))
    a = m.simulate(t_end=numpy.int64(2), params={"l": numpy.float32(2.5)}, max_events=numpy.int32(50))
    b = m.simulate(t_end=2, params={"l": float(numpy.float32(2.5))}, max_events=50)
    assert numpy.array_equal(a.array, b.array)


def test_a_missing_or_broken_model_file_is_an_error(tmp_path):
    with pytest.raises(elgen.Error, match="no such file"):
        elgen.Model(tmp_path / "none.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "broken"\n[coordinates]\nq = { initial = 0 }\n[lagrangian]\nL = "q_dot^2/2 +"\n')
    status, _, err = elsim(broken, check=False)
    with pytest.raises(elgen.Error) as raised:
        elgen.Model(broken)
    # (the same message but for the temporary directory's process number)
    unnumbered = lambda text: re.sub(r"\.tmp-[0-9]+", ".tmp-N", text.strip())
    assert status == 1 and unnumbered(str(raised.value)) == unnumbered(err)
    assert "broken.toml" in str(raised.value)


def test_options_that_do_not_go_together_compile_nothing(capfd):
    m = elgen.Model(model_path("seated_swing"))
    capfd.readouterr()
    with pytest.raises(elgen.UsageError, match="--slack follow does not combine yet"):
        m.simulate(slack="follow", sensitivity=True)  # would need a followed, linearized entry
    assert "compiling" not in capfd.readouterr().err
