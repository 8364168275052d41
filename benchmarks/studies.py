"""Studies on Dask: per-case overhead, scaling over local workers, start-up time (printed as ratios).

Prints
* a 16-case chapter 7 sweep on one worker: the study's wall time (from the first task submitted
  to the last result) over the sum of its cases' stepping loops (goal <= 1.5), and the whole
  command's wall time (cluster start included);
* a 64-case sweep on two local workers against one: the speed-up (goal >= 1.6);
* ``irb140 --help`` and ``irb140 plan`` start-up (goal <= 0.6 s each);
* with ``--monte-carlo N``: an N-sample ``irb140 robustness`` study of hc-s on two workers, for
  the orbital and the PD controller, and the orbital one again on one worker (its rows must be
  identical).

Each study runs in a fresh temporary folder through the installed ``irb140`` command; both sides
of a ratio are timed the same way on the same input.

    python benchmarks/studies.py [--monte-carlo 1000]
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import subprocess
import sys
import tempfile
import time

from irb140.scenario import SHIPPED

ROOT = pathlib.Path(__file__).resolve().parents[1]
CH7 = SHIPPED / "thesis" / "chapter7" / "hc-sl-rt0.04.toml"
HC_S = SHIPPED / "thesis" / "hc-s.toml"
TIMES = {"loop_time_s", "case_time_s"}


def irb140(*args: str) -> tuple[dict | None, float]:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "irb140.cli.main", *args], capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode not in (0, 1):
        sys.exit(f"irb140 {' '.join(args)} failed ({done.returncode}): {done.stderr.strip()[-500:]}")
    return (json.loads(done.stdout) if "--json" in args else None), wall


def radii(n: int) -> str:
    return ",".join(f"{0.03 + 0.03 * k / (n - 1):.5f}" for k in range(n))


def sweep(n: int, workers: int, folder: pathlib.Path) -> tuple[dict, float]:
    return irb140(
        "sweep",
        str(CH7),
        "--param",
        f"segments[0].transition.radius={radii(n)}",
        "--workers",
        str(workers),
        "--out",
        str(folder),
        "--json",
    )


def start_up(*args: str, repeat: int = 5) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "irb140.cli.main", *args], capture_output=True, check=False)
        best = min(best, time.perf_counter() - start)
    return best


def rows(path: pathlib.Path) -> dict:
    with open(path, newline="") as fh:
        return {r["case"]: {k: v for k, v in r.items() if k not in TIMES} for r in csv.DictReader(fh)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--monte-carlo", type=int, default=0, metavar="N", help="also run an N-sample study")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        irb140("build-fmus", "--out", str(work / "warm"))  # FMUs current in the user cache too
        out, wall = sweep(16, 1, work / "s16")
        loops = sum(c["loop_time_s"] for c in out["cases"])
        print(
            f"16-case chapter 7 sweep, 1 worker: study {out['wall_time_s']:.2f} s, sum of stepping loops "
            f"{loops:.2f} s, ratio {out['wall_time_s'] / loops:.2f} (goal <= 1.5); whole command {wall:.2f} s "
            f"({wall / loops:.2f}x the loops, the cluster's start included)"
        )
        one, wall1 = sweep(64, 1, work / "s64-1")
        two, wall2 = sweep(64, 2, work / "s64-2")
        print(
            f"64-case sweep: 1 worker {one['wall_time_s']:.2f} s, 2 workers {two['wall_time_s']:.2f} s, "
            f"speed-up {one['wall_time_s'] / two['wall_time_s']:.2f} (goal >= 1.6); whole commands "
            f"{wall1:.2f} s and {wall2:.2f} s, speed-up {wall1 / wall2:.2f}"
        )
        assert rows(work / "s64-1" / "sweep.csv") == rows(work / "s64-2" / "sweep.csv")
        print(
            f"start-up: irb140 --help {start_up('--help'):.2f} s, irb140 plan hc-s "
            f"{start_up('plan', str(HC_S)):.2f} s (goal <= 0.6 s each, best of 5)"
        )
        if args.monte_carlo:
            n = str(args.monte_carlo)
            for controller in ("orbital", "pd"):
                data, wall = irb140(
                    "robustness",
                    str(HC_S),
                    "--samples",
                    n,
                    "--seed",
                    "2014",
                    "--controller",
                    controller,
                    "--workers",
                    "2",
                    "--out",
                    str(work / f"mc-{controller}"),
                    "--json",
                    "--no-plots",
                )
                print(
                    f"{n}-sample robustness of hc-s, {controller}, 2 workers: {wall:.1f} s, success rate "
                    f"{data['success_rate']:.3f}, counts {data['counts']}"
                )
                for key in ("period_s", "max_task_error_m", "peak_torque_nm"):
                    q = data[key]
                    print(f"  {key}: p50 {q['p50']:.5g}, p95 {q['p95']:.5g}, max {q['max']:.5g}")
                print(
                    "  worst: "
                    + "; ".join(
                        f"#{w['sample']} {w.get('status')} {w.get('max_task_error_m')}" for w in data["worst"][:3]
                    )
                )
            _, wall = irb140(
                "robustness",
                str(HC_S),
                "--samples",
                n,
                "--seed",
                "2014",
                "--workers",
                "1",
                "--out",
                str(work / "mc-1"),
                "--json",
                "--no-plots",
            )
            same = rows(work / "mc-1" / "robustness.csv") == rows(work / "mc-orbital" / "robustness.csv")
            print(f"the same {n} samples on 1 worker: {wall:.1f} s; rows identical to 2 workers: {same}")


if __name__ == "__main__":
    main()
