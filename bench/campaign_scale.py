"""The campaign viewer at 1000 trials, and what `crux eval --trace` costs in wall time.

1. `crux eval TREE --task lego_stack --trials K --seed 0` twice, `--no-trace` then `--trace`
   (the same seeds, so the same trials): the traced/untraced ratio of the whole command's
   wall time and of each trial's (`results.json` `timing.trial_wall_s`).
2. The traced run is grown to N trials: its results.json rows repeated with new indices and
   seeds (every fifth a failure at one of the tree's leaves, reason with a number, as in
   bench/eval_scale.py), and every trace table's rows copied per new trial. Then the time of
   `campaign()` in process, of `GET /api/campaign` from the real server, and of the campaign
   page in Debian chromium (Playwright) from navigation to the table drawn, a sort and a
   filter; medians of `--repeat` loads.

    MUJOCO_GL=egl .venv/bin/python bench/campaign_scale.py [--trials 3] [--size 1000]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
CRUX = str(Path(sys.executable).with_name("crux"))
TREE = "trees/lego_stack_mppe.yaml"
CHROMIUM = "/usr/bin/chromium"
TRIAL_TABLES = ("nodes", "ticks", "status_changes", "blackboard", "frames")


def crux_eval(out: Path, trials: int, trace: bool) -> float:
    """Wall seconds of one `crux eval` (a fresh process, as a user runs it)."""
    args = [CRUX, "eval", TREE, "--task", "lego_stack", "--trials", str(trials), "--seed", "0"]
    args += ["--noise", "6,2", "--out", str(out), "--trace" if trace else "--no-trace"]
    t = time.perf_counter()
    subprocess.run(args, cwd=ROOT, env={**os.environ, "MUJOCO_GL": "egl"}, check=True,
                   capture_output=True)  # fmt: skip
    return time.perf_counter() - t


def trace_cost(plain: Path, traced: Path, trials: int) -> None:
    """Print the traced/untraced wall time of the same trials, whole and per trial."""
    wall = {"untraced": crux_eval(plain, trials, False), "traced": crux_eval(traced, trials, True)}
    per = [json.loads((d / "results.json").read_text())["timing"]["trial_wall_s"]
           for d in (plain, traced)]  # fmt: skip
    trace_mb = (traced / "trace.sqlite").stat().st_size / 1e6
    frames = len(list((traced / "frames").glob("*"))) if (traced / "frames").is_dir() else 0
    print(f"{TREE}, lego_stack, --noise 6,2, seeds 0-{trials - 1}")
    print(f"crux eval wall s: untraced {wall['untraced']:.2f}, traced {wall['traced']:.2f}, "
          f"ratio {wall['traced'] / wall['untraced']:.3f}")  # fmt: skip
    for i, (a, b) in enumerate(zip(*per, strict=True)):
        print(f"  trial {i}: untraced {a:.2f} s, traced {b:.2f} s, ratio {b / a:.3f}")
    print(f"  sum of trials: ratio {sum(per[1]) / sum(per[0]):.3f}; trace {trace_mb:.2f} MB, "
          f"{frames} wrist frames")  # fmt: skip


def grow(run: Path, n: int) -> None:
    """Repeat the run's rows and trace trials until it has `n` trials."""
    doc = json.loads((run / "results.json").read_text())
    source = doc["rows"]
    k = len(source)
    db = sqlite3.connect(run / "trace.sqlite")
    paths = [r[0] for r in db.execute("SELECT path FROM nodes WHERE trial=0 ORDER BY ord")]
    leaves = [p for p in paths if not any(q.startswith(p + "/") for q in paths)][:6]
    rows = []
    for i in range(n):
        row = dict(source[i % k], index=i, seed=i)
        if i % 5 == 4:
            row.update(success=False, partial=False, outcome="failure",
                       failed_node=leaves[i % len(leaves)],
                       failure_reason=f"seat missed by {i % 97 / 10:.1f} mm")  # fmt: skip
        rows.append(row)
    (run / "results.json").write_text(json.dumps({**doc, "trials": n, "rows": rows}, indent=2))
    for table in TRIAL_TABLES:
        cols = [r[1] for r in db.execute(f"PRAGMA table_info({table})")]
        rest = ", ".join(c for c in cols if c != "trial")
        for start in range(k, n, k):
            db.execute(
                f"INSERT INTO {table} (trial, {rest}) SELECT trial + ?, {rest} FROM {table} "
                "WHERE trial < ? AND trial + ? < ?",
                (start, k, start, n),
            )
    db.executemany("INSERT OR REPLACE INTO trials VALUES (?, ?)", [(i, i) for i in range(n)])
    db.commit()
    db.close()


def median_s(f: Any, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def page_times(url: str, n: int, repeat: int) -> dict[str, float]:
    """Chromium: navigation to the table's first rows drawn (and its count says n), a sort by
    cycle time, the next page, a filter typed, each the median of `repeat` fresh page loads."""
    from playwright.sync_api import sync_playwright

    loads, sorts, pages, filters = [], [], [], []
    drawn = f"document.querySelector('#shown').textContent.startsWith('{n} of {n}')"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True,
                                    args=["--no-sandbox", "--disable-gpu"])  # fmt: skip
        for _ in range(repeat):
            page = browser.new_page(viewport={"width": 1500, "height": 900})
            t = time.perf_counter()
            page.goto(url)
            page.wait_for_function(drawn)
            page.wait_for_selector("#trials tbody tr")
            loads.append(time.perf_counter() - t)
            t = time.perf_counter()
            page.click("th[data-key=cycle_time_s]")
            page.wait_for_selector("th[data-key=cycle_time_s][data-sorted=up]")
            sorts.append(time.perf_counter() - t)
            t = time.perf_counter()
            page.click("#next")
            page.wait_for_function(
                "document.querySelector('#rows').textContent.startsWith('rows 101')"
            )
            pages.append(time.perf_counter() - t)
            t = time.perf_counter()
            page.fill("#filter", "seat missed")
            page.wait_for_function(
                "document.querySelector('#shown').textContent.startsWith('" + str(n // 5) + " of')"
            )
            filters.append(time.perf_counter() - t)
            rows = page.locator("#trials tbody tr").count()
            page.close()
        browser.close()
    return {
        "page load to table s": statistics.median(loads),
        "sort s": statistics.median(sorts),
        "next page s": statistics.median(pages),
        "filter s": statistics.median(filters),
        "rows in the DOM after the filter": rows,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=3, help="trials per crux eval")
    parser.add_argument("--size", type=int, default=1000, help="trials in the grown run")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--source", type=Path, help="a traced eval run: grow it, skip step 1")
    args = parser.parse_args()
    from crux.viewer.campaign import campaign
    from crux.viewer.server import ViewerServer

    with tempfile.TemporaryDirectory() as tmp:
        traced = args.source or Path(tmp) / "traced"
        if args.source is None:
            trace_cost(Path(tmp) / "plain", traced, args.trials)
        big = Path(tmp) / "big"
        shutil.copytree(traced, big)
        t = time.perf_counter()
        grow(big, args.size)
        print(f"grown to {args.size} trials in {time.perf_counter() - t:.1f} s: "
              f"trace {(big / 'trace.sqlite').stat().st_size / 1e6:.0f} MB")  # fmt: skip
        result: dict[str, float] = {"campaign() s": median_s(lambda: campaign(big), args.repeat)}
        server = ViewerServer(big)
        server.start()
        try:
            with urllib.request.urlopen(server.url + "api/campaign") as r:
                size = len(r.read())
            result["GET /api/campaign s"] = median_s(
                lambda: urllib.request.urlopen(server.url + "api/campaign").read(), args.repeat
            )
            result["/api/campaign kB"] = size / 1e3
            result.update(page_times(server.url, args.size, args.repeat))
        finally:
            server.shutdown()
            server.server_close()
        for key, value in result.items():
            print(f"| {key} | {value:.3f} |")


if __name__ == "__main__":
    main()
