"""Real-time factors of the co-simulation: fmu engine vs direct engine (issue: speed goals).

Prints, for a scenario (default: the thesis hc-s case):
* the stepping loop's real-time factor for each engine (best of --repeat runs),
* the ratio of the two loops,
* the whole ``irb140 simulate`` command's wall time for each engine and their ratio.

and the fmu engine's loop with the sensor unit in the system (encoder
quantisation and noise), against the nominal loop without it.

Goals on the 2-core reference machine: the fmu engine >= 40x real time on hc-s
(>= 30x on hc-r, with its friction events), the direct engine >= 60x, and the fmu
engine's whole command <= 3x the direct engine's.

    python benchmarks/realtime.py [--scenario FILE] [--repeat N]
"""

from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


SENSOR = (("sensor", "resolution", "5.99e-6"), ("sensor", "noise_q", "1e-4"), ("sensor", "noise_qd", "1e-2"))


def loop_times(scenario: pathlib.Path, fmu_dir: pathlib.Path, repeat: int) -> dict[str, tuple[float, float]]:
    from irb140_fmus.build import ensure_built
    from irb140.cli.cosim import SimOptions, build_system
    from irb140.model.parameters import SAMPLE_TIME
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario
    from irb140_orchestrator import run, system_from_dict

    text = scenario.read_text()
    planned = plan(load_scenario(scenario))
    fmus = ensure_built(fmu_dir)
    out = {}
    cases = {"fmu": SimOptions(engine="fmu"), "direct": SimOptions(engine="direct"),
             "fmu + sensor": SimOptions(engine="fmu", overrides=SENSOR)}
    for label, options in cases.items():
        engine = options.engine
        system = system_from_dict(build_system(text, planned, fmus, options))
        best = None
        for _ in range(repeat):
            res = run(system, engine=engine)
            assert res.completed, res.message
            per_step = res.wall_time_s / res.steps
            best = per_step if best is None else min(best, per_step)
        out[label] = (best, SAMPLE_TIME / best)
    return out


def command_time(scenario: pathlib.Path, engine: str, fmu_dir: pathlib.Path, repeat: int) -> float:
    best = None
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            done = subprocess.run(
                [sys.executable, "-m", "irb140.cli.main", "simulate", str(scenario), "--out", tmp,
                 "--engine", engine, "--fmu-dir", str(fmu_dir)],
                capture_output=True, text=True,
            )
            # 0 completed; 1 the thesis's hc splines' joint speed excess, as planned: a whole run either way.
            if done.returncode not in (0, 1):
                raise SystemExit(f"simulate failed: {done.stderr.strip()}")
            elapsed = time.perf_counter() - t0
        best = elapsed if best is None else min(best, elapsed)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(ROOT / "scenarios" / "thesis" / "hc-s.toml"))
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    scenario = pathlib.Path(args.scenario)
    with tempfile.TemporaryDirectory() as fmu_dir:
        loops = loop_times(scenario, pathlib.Path(fmu_dir), args.repeat)
        commands = {e: command_time(scenario, e, pathlib.Path(fmu_dir), max(2, args.repeat // 2)) for e in ("fmu", "direct")}
    print(f"scenario: {scenario.name}")
    for engine, (per_step, rtf) in loops.items():
        print(f"  {engine:12s} loop: {per_step * 1e6:7.1f} us per 4 ms step, real-time factor {rtf:6.1f}x")
    print(f"  loop ratio fmu/direct: {loops['fmu'][0] / loops['direct'][0]:.2f}")
    print(f"  loop ratio (fmu + sensor)/fmu: {loops['fmu + sensor'][0] / loops['fmu'][0]:.2f}")
    for engine, seconds in commands.items():
        print(f"  {engine:6s} whole command: {seconds:.2f} s")
    print(f"  command ratio fmu/direct: {commands['fmu'] / commands['direct']:.2f} (goal <= 3)")
    # Issue 13's goals: the fmu engine >= 40x on hc-s (>= 30x on hc-r, whose friction events
    # cost more), the direct engine >= 60x.
    fmu_goal = 30.0 if scenario.stem == "hc-r" else 40.0
    for engine, goal in (("fmu", fmu_goal), ("direct", 60.0)):
        print(f"  {engine} real-time factor goal >= {goal:.0f}x: {'met' if loops[engine][1] >= goal else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
