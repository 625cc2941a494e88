# simulate(slack="follow"): the rope followed through its slack phases (the entry compiled with the
# model's relaxed twin), with elsim's bytes for the same options; also as a section.
import elgen
from conftest import elsim, model_path, read_bytes


def test_a_followed_run_has_elsims_bytes(tmp_path):
    path = model_path("rope_pendulum")
    m = elgen.Model(path)
    for extra, keywords in (([], {}), (["--poincare", "slack:tension"], {"poincare": "slack:tension"})):
        a, ae = tmp_path / "elsim.csv", tmp_path / "elsim_events.csv"
        elsim(path, "--slack", "follow", "--t-end", "6", *extra, "--output", a, "--events", ae)
        r = m.simulate(t_end=6, slack="follow", **keywords)
        b, be = tmp_path / "mine.csv", tmp_path / "mine_events.csv"
        r.write_csv(b)
        r.write_events_csv(be)
        assert read_bytes(a) == read_bytes(b) and read_bytes(ae) == read_bytes(be)
        labels = [e["event"] for e in r.events]
        assert "slack:tension" in labels and "taut:tension" in labels
        assert r.columns[-1] == "r_l"
    assert len(r) == labels.count("slack:tension") and r.outcome == "completed"
