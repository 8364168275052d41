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

    python benchmarks/studies.py [--monte-carlo 1000] [--docs docs/generated]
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

from doctables import TIMED, docs_argument, table, write

from irb140.scenario import SHIPPED

ROOT = pathlib.Path(__file__).resolve().parents[1]
CH7 = SHIPPED / "thesis" / "chapter7" / "hc-sl-rt0.04.toml"
HC_S = SHIPPED / "thesis" / "hc-s.toml"
TIMES = {"loop_time_s", "case_time_s"}


#: The command that writes this benchmark's page of the docs.
COMMAND = "python benchmarks/studies.py --monte-carlo 1000 --docs docs/generated"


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
    docs_argument(parser)
    args = parser.parse_args()
    timed_lines, sections = [], []
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        irb140("build-fmus", "--out", str(work / "warm"))  # FMUs current in the user cache too
        out, wall = sweep(16, 1, work / "s16")
        loops = sum(c["loop_time_s"] for c in out["cases"])
        timed_lines.append(
            f"- {TIMED} A 16-case chapter 7 sweep on one worker took {out['wall_time_s'] / loops:.2f}× the sum of its "
            f"cases' stepping loops ({(out['wall_time_s'] - loops) / 16 * 1e3:.0f} ms per case beyond its loop)."
        )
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
        timed_lines.append(
            f"- {TIMED} 64 cases ran {one['wall_time_s'] / two['wall_time_s']:.2f}× faster on two local workers than "
            f"on one ({wall1 / wall2:.2f}× for the whole command, the cluster's start included)."
        )
        help_s, plan_s = start_up("--help"), start_up("plan", str(HC_S))
        timed_lines.append(
            f"- {TIMED} `irb140 --help` starts in {help_s:.2f} s; `irb140 plan` of hc-s takes {plan_s:.2f} s."
        )
        print(
            f"start-up: irb140 --help {help_s:.2f} s, irb140 plan hc-s {plan_s:.2f} s (goal <= 0.6 s each, best of 5)"
        )
        if args.monte_carlo:
            n = str(args.monte_carlo)
            studies = {}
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
                studies[controller] = (data, wall, work / f"mc-{controller}" / "robustness.csv")
                print(
                    f"{n}-sample robustness of hc-s, {controller}, 2 workers: {wall:.1f} s, success rate "
                    f"{data['success_rate']:.3f}, counts {data['counts']}"
                )
                for key in ("period_s", "max_task_error_m", "peak_torque_nm"):
                    q = data[key]
                    print(f"  {key}: p50 / p95 / max {_three(q, 1.0, 5)}")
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
            sections.append(monte_carlo_section(int(n), studies, same))
    sections.append("### Speed\n\n" + "\n".join(timed_lines))
    if args.docs:
        path = write(args.docs, "studies", COMMAND, sections)
        print(f"wrote {path}")


#: The Monte Carlo study's controllers, as the page names them.
CONTROLLER_NAMES = {"orbital": "orbital (5.9), shaped LQR", "pd": "PD with gravity compensation"}


def _three(q: dict, scale: float = 1.0, digits: int = 3) -> str:
    """p50 / p95 / max, or "–" where no sample gave a value (a period of no completed sample)."""
    return " / ".join("–" if q[k] is None else f"{q[k] * scale:.{digits}g}" for k in ("p50", "p95", "max"))


def monte_carlo_section(n: int, studies: dict, same: bool) -> str:
    """The Monte Carlo study as a Markdown section: the percentiles, the worst samples."""
    import irb140

    planned = irb140.plan(HC_S).period
    summary, worst = [], []
    for controller, (data, _, _) in studies.items():
        counts = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in sorted(data["counts"].items()))
        summary.append(
            [
                CONTROLLER_NAMES[controller],
                f"{round(data['success_rate'] * n)} of {n} ({counts})",
                _three(data["period_s"], 1.0, 4),
                _three(data["max_task_error_m"], 1e3, 2),
                _three(data["peak_torque_nm"], 1.0, 3),
            ]
        )
        for w in data["worst"][:3]:
            worst.append(
                [
                    controller,
                    str(w["sample"]),
                    w["status"],
                    f"{w['max_task_error_m'] * 1e3:.4g}",
                    f"{w['payload_kg']:.3f}",
                ]
            )
    from irb140.study.cases import went_as_planned

    # The summary's rule for the periods: the samples that went as planned (the CSV writes true/false).
    flags = ("as_planned", "completed")
    done = [
        float(r["period_s"])
        for r in rows(studies["orbital"][2]).values()
        if went_as_planned({k: r[k] == "true" for k in flags if k in r})
    ]
    early = [p for p in done if p < planned - 0.002]
    bullets = [
        f"- The orbital loop keeps every sample within {studies['orbital'][0]['max_task_error_m']['max'] * 1e3:.2f} mm "
        f"of the path; with the PD controller {round(studies['pd'][0]['success_rate'] * n)} of {n} go as planned.",
        f"- {len(early)} orbital samples finish more than half a step before the planned {planned:.4f} s"
        + (f" (down to {min(early):.4f} s)." if early else "."),
        f"- The same {n} samples on one worker gave {'identical' if same else 'DIFFERENT'} rows.",
    ] + [f"- {TIMED} The {c} study took {wall:.0f} s on two local workers." for c, (_, wall, _) in studies.items()]
    return (
        f"### Monte Carlo: hc-s, {n} samples, seed 2014, the default ranges\n\n"
        + table(
            [
                "controller",
                "as planned (by status)",
                "period (s) p50 / p95 / max",
                "max deviation (mm) p50 / p95 / max",
                "peak |τ| (N·m) p50 / p95 / max",
            ],
            summary,
        )
        + "\n\n"
        + "\n".join(bullets)
        + "\n\nThe worst samples (the failed first, then the largest deviations; a test runs the first of each "
        "again and compares):\n\n"
        + table(["controller", "sample", "status", "max deviation (mm)", "payload (kg)"], worst)
    )


if __name__ == "__main__":
    main()
