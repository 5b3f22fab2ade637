"""How an evaluation's files scale to 10 000 trials: the wall time and peak memory of what
`crux eval` does after the trials (results.json, the plots, report.md, trials.csv) and of
reading trials.jsonl back for `--resume`.

The rows are a real run's rows (RUN_DIR/results.json, e.g. the one `make demo` writes),
repeated with new indices and seeds; every fifth fails with a cause that carries a measured
number, as misses do. Each size runs in a fresh process, so its peak RSS is its own.

    .venv/bin/python bench/eval_scale.py runs/<demo run> --sizes 1000,10000
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def rows_like(source: list[dict[str, Any]], n: int) -> list[dict[str, Any]]:
    """`n` rows cycled from `source`; every fifth a miss with a numbered cause."""
    out = []
    for i in range(n):
        row = dict(source[i % len(source)], index=i, seed=i)
        if i % 5 == 4:
            row.update(success=False, outcome="failure", failed_node="mppe/place/insert",
                       failure_reason=f"still {i % 97 / 10:.1f} mm above the goal")  # fmt: skip
        out.append(row)
    return out


def child(run: Path, n: int) -> dict[str, float]:
    """One size, in this (fresh) process: seconds per step and the peak RSS in MB."""
    from crux.evaluation.campaign import SETTINGS_FILE, TRIALS_FILE, _finished
    from crux.evaluation.report import summarise, write_plots, write_report, write_rows

    doc = json.loads((run / "results.json").read_text())
    rows = rows_like(doc["rows"], n)
    times: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        t = time.perf_counter()
        with (out / TRIALS_FILE).open("w") as log:
            for row in rows:
                log.write(json.dumps({"row": row, "wall_s": 1.0}) + "\n")
        (out / SETTINGS_FILE).write_text(json.dumps({"base": {}, "perception": None,
                                                     "faults": []}))  # fmt: skip
        times["trials.jsonl write s"] = time.perf_counter() - t
        t = time.perf_counter()
        done = _finished(out, {"base": {}, "perception": None, "faults": []})
        assert len(done) == n
        times["resume read s"] = time.perf_counter() - t
        t = time.perf_counter()
        doc = {**doc, "trials": n, "rows": rows, "summary": summarise(rows, [])}
        (out / "results.json").write_text(json.dumps(doc, indent=2) + "\n")
        times["summary + results.json s"] = time.perf_counter() - t
        t = time.perf_counter()
        plots = write_plots(rows, out)
        times["plots s"] = time.perf_counter() - t
        t = time.perf_counter()
        write_rows(rows, out)
        report = write_report(doc, plots, out)
        times["report.md + trials.csv s"] = time.perf_counter() - t
        times["report.md kB"] = report.stat().st_size / 1e3
        times["results.json MB"] = (out / "results.json").stat().st_size / 1e6
    times["peak RSS MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="a run folder with results.json")
    parser.add_argument("--sizes", default="1000,10000")
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(args.run, args.child)))
        return
    sizes = [int(s) for s in args.sizes.split(",")]
    results = {}
    for n in sizes:
        done = subprocess.run([sys.executable, __file__, str(args.run), "--child", str(n)],
                              capture_output=True, text=True, check=True)  # fmt: skip
        results[n] = json.loads(done.stdout.splitlines()[-1])
    keys = list(results[sizes[0]])
    print("| step | " + " | ".join(f"{n} trials" for n in sizes) + " |")
    print("|---|" + "---|" * len(sizes))
    for key in keys:
        print(f"| {key} | " + " | ".join(f"{results[n][key]:.2f}" for n in sizes) + " |")


if __name__ == "__main__":
    main()
