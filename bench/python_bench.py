"""Benchmark 10: the Python module's overhead. A simulate() call against the same run timed in C++
inside the module (the same run_kept, the model loaded): the difference is what Python adds
(options, the call, the Run object and its numpy views). Medians of repeated runs, in one process.

    PYTHONPATH=build-bench/python /usr/bin/python3 bench/python_bench.py MODEL.toml
"""
import statistics
import sys
import time

import elgen


def median_call(m, repeats, **keywords):
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        m.simulate(**keywords)
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds)


def row(m, label, repeats, **keywords):
    options = elgen._run_options(keywords.get("t_start"), keywords.get("t_end"), None, None,
                                 keywords.get("sample_dt"), None, None, None, None, None, None, None, False, None,
                                 False)
    m.simulate(**keywords)  # loaded, warm
    base = statistics.median(m._file.time_runs(options, repeats))
    call = median_call(m, repeats, **keywords)
    r = m.simulate(**keywords)
    copied = "no" if not r.array.flags.owndata else "yes"
    print(f"| {label} | {len(r)} | {base * 1e6:.1f} | {call * 1e6:.1f} | {(call - base) * 1e6:.1f} | "
          f"{call / base:.3f} | {copied} |")
    return call - base


def main():
    path = sys.argv[1]
    m = elgen.Model(path)
    print(f"## 10. Python: a simulate() call against the same run in C++ ({m.name}, median of repeated runs)")
    print()
    print("| run | rows | C++ run (us) | simulate() (us) | overhead (us) | ratio | trajectory copied |")
    print("|---|---|---|---|---|---|---|")
    short = row(m, "short: t = 0..0.1", 2001, t_end=0.1, sample_dt=0.01)
    row(m, "t = 0..10", 201, t_end=10)
    row(m, "10^6 rows: t = 0..10^4, sample_dt 0.01", 5, t_end=1e4, sample_dt=0.01)
    print()
    print(f"Target: a short run's overhead under 50 us ({'met' if short < 50e-6 else 'not met'}); "
          "a 10^6-row trajectory handed over without a copy.")


if __name__ == "__main__":
    main()
