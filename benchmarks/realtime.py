"""Real-time factors of the co-simulation: both flavours of units, in our master and C masters.

Prints, for a scenario (default: the thesis hc-s case):
* the stepping loop's real-time factor for each engine with the Python units (best of --repeat
  runs), the ratio of the two loops, and the fmu engine's loop with the sensor unit in the
  system (encoder quantisation and noise) against the nominal loop without it;
* the whole ``irb140 simulate`` command's wall time for each engine and their ratio;
* the native units (the numeric core, no Python): their loop through our master (fmu engine),
  through our C host (tests/fmus/c_host/fmi2_host.c, Gauss-Seidel, nothing recorded, to the end
  of the motion) and, where OMSimulator is found (``OMSIMULATOR_HOME``), through OMSimulator's
  own stepping of the exported package (benchmarks/oms_host.c, ``oms_stepUntil`` alone), and the
  Python units in the C host for comparison.

Goals on the 2-core reference machine: the Python units through the fmu engine >= 51x real time
on hc-s (issue 28; >= 30x on hc-r, with its friction events), the direct engine >= 60x, the fmu
engine's whole command <= 3x the direct engine's; the native units >= 150x through our master
and >= 1000x in a C master.

    python benchmarks/realtime.py [--scenario FILE] [--repeat N] [--docs docs/generated]
"""

from __future__ import annotations

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

from doctables import TIMED, docs_argument, table, write

from irb140.scenario import SHIPPED

ROOT = pathlib.Path(__file__).resolve().parents[1]


SENSOR = (("sensor", "resolution", "5.99e-6"), ("sensor", "noise_q", "1e-4"), ("sensor", "noise_qd", "1e-2"))


#: The command that writes this benchmark's page of the docs.
COMMAND = "python benchmarks/realtime.py --docs docs/generated"


def loop_times(scenario: pathlib.Path, fmu_dir: pathlib.Path, repeat: int) -> dict[str, tuple[float, float]]:
    from irb140.cosim import SimOptions, build_system
    from irb140.model.parameters import SAMPLE_TIME
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario
    from irb140_fmus.build import ensure_built
    from irb140_orchestrator import run, system_from_dict

    text = scenario.read_text()
    planned = plan(load_scenario(scenario))
    fmus = ensure_built(fmu_dir)
    out = {}
    cases = {
        "fmu": SimOptions(engine="fmu"),
        "direct": SimOptions(engine="direct"),
        "fmu + sensor": SimOptions(engine="fmu", overrides=SENSOR),
    }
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


def native_times(scenario: pathlib.Path, fmu_dir: pathlib.Path, repeat: int) -> dict[str, float]:
    """The native units' (and for comparison the Python units') real-time factors in our master
    and in C masters."""
    from irb140.cosim import SimOptions, build_system, unit_fmus
    from irb140.model.parameters import SAMPLE_TIME
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario
    from irb140_orchestrator import run, system_from_dict

    sys.path.insert(0, str(ROOT / "tests" / "fmus" / "c_host"))
    from system_file import ORDER, STOP, host_system

    text = scenario.read_text()
    planned = plan(load_scenario(scenario))
    out: dict[str, float] = {}
    systems = {}
    for native in (True, False):
        options = SimOptions(native=native)
        systems[native] = build_system(text, planned, unit_fmus(text, planned, options, fmu_dir), options)
    spec = system_from_dict(systems[True])
    best = min(run(spec, engine="fmu").wall_time_s / max(1, run(spec, engine="fmu").steps) for _ in range(repeat))
    out["native, our master (fmu engine)"] = SAMPLE_TIME / best
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        host = work / "fmi2_host"
        subprocess.run(
            [cc, "-O2", "-o", str(host), str(ROOT / "tests" / "fmus" / "c_host" / "fmi2_host.c"), "-ldl"], check=True
        )
        for native, label in ((True, "native, our C host"), (False, "python, our C host")):
            folder = work / ("native" if native else "python")
            folder.mkdir()
            file = host_system(systems[native], folder, ORDER, [], STOP)
            times = []
            for _ in range(repeat):
                done = subprocess.run([str(host), str(file)], capture_output=True, text=True, timeout=600)
                words = done.stderr.strip().splitlines()[-1].split()  # host: N steps in T s, ...
                times.append(float(words[4]) / int(words[1]))
            out[label] = SAMPLE_TIME / min(times)
        home = os.environ.get("OMSIMULATOR_HOME", "")
        if home and (pathlib.Path(home) / "bin" / "OMSimulator").exists():
            lib = pathlib.Path(home) / "lib" / "x86_64-linux-gnu"
            oms_host = work / "oms_host"
            subprocess.run(
                [
                    cc,
                    "-O2",
                    "-o",
                    str(oms_host),
                    str(ROOT / "benchmarks" / "oms_host.c"),
                    f"-I{home}/include",
                    f"-L{lib}",
                    "-lOMSimulator",
                    f"-Wl,-rpath,{lib}",
                ],
                check=True,
            )
            from irb140.packages import export

            (work / "ssp").mkdir()
            package = export(scenario, SimOptions(native=True), work / "ssp", fmu_dir)[0]
            motion = len(run(spec, engine="fmu").rows) * SAMPLE_TIME
            elapsed = min(
                float(
                    subprocess.run(
                        [str(oms_host), str(package), repr(motion)],
                        capture_output=True,
                        text=True,
                        cwd=package.parent,
                        timeout=600,
                    ).stdout.split()[-1]
                )
                for _ in range(repeat)
            )
            out["native, OMSimulator's stepping"] = motion / elapsed
    return out


def command_time(scenario: pathlib.Path, engine: str, fmu_dir: pathlib.Path, repeat: int) -> float:
    best = None
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            done = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "irb140.cli.main",
                    "simulate",
                    str(scenario),
                    "--out",
                    tmp,
                    "--engine",
                    engine,
                    "--fmu-dir",
                    str(fmu_dir),
                ],
                capture_output=True,
                text=True,
            )
            # 0 completed; 1 the thesis's hc splines' joint speed excess, as planned: a whole run either way.
            if done.returncode not in (0, 1):
                raise SystemExit(f"simulate failed: {done.stderr.strip()}")
            elapsed = time.perf_counter() - t0
        best = elapsed if best is None else min(best, elapsed)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(SHIPPED / "thesis" / "hc-s.toml"))
    parser.add_argument("--repeat", type=int, default=5)
    docs_argument(parser)
    args = parser.parse_args()
    scenario = pathlib.Path(args.scenario)
    with tempfile.TemporaryDirectory() as fmu_dir:
        loops = loop_times(scenario, pathlib.Path(fmu_dir), args.repeat)
        commands = {
            e: command_time(scenario, e, pathlib.Path(fmu_dir), max(2, args.repeat // 2)) for e in ("fmu", "direct")
        }
        natives = native_times(scenario, pathlib.Path(fmu_dir), args.repeat)
    print(f"scenario: {scenario.name}")
    for engine, (per_step, rtf) in loops.items():
        print(f"  {engine:12s} loop: {per_step * 1e6:7.1f} us per 4 ms step, real-time factor {rtf:6.1f}x")
    print(f"  loop ratio fmu/direct: {loops['fmu'][0] / loops['direct'][0]:.2f}")
    print(f"  loop ratio (fmu + sensor)/fmu: {loops['fmu + sensor'][0] / loops['fmu'][0]:.2f}")
    for engine, seconds in commands.items():
        print(f"  {engine:6s} whole command: {seconds:.2f} s")
    print(f"  command ratio fmu/direct: {commands['fmu'] / commands['direct']:.2f} (goal <= 3)")
    for label, rtf in natives.items():
        print(f"  {label:34s} real-time factor {rtf:8.1f}x")
    # The goals: the Python units through the fmu engine >= 51x on hc-s (>= 30x on hc-r, whose
    # friction events cost more), the direct engine >= 60x; the native units >= 150x through our
    # master, >= 1000x in a C master (our C host, or OMSimulator's stepping).
    fmu_goal = 30.0 if scenario.stem == "hc-r" else 51.0
    for engine, goal in (("fmu", fmu_goal), ("direct", 60.0)):
        print(
            f"  python units, {engine} engine, goal >= {goal:.0f}x: {'met' if loops[engine][1] >= goal else 'NOT met'}"
        )
    ours = natives["native, our master (fmu engine)"]
    c_master = max(v for k, v in natives.items() if k.startswith("native,") and "our master" not in k)
    print(f"  native units, our master, goal >= 150x: {'met' if ours >= 150.0 else 'NOT met'}")
    print(f"  native units, a C master, goal >= 1000x: {'met' if c_master >= 1000.0 else 'NOT met'}")
    if args.docs:
        path = write(
            args.docs,
            "realtime",
            COMMAND,
            page_sections(scenario, loops, commands, natives),
        )
        print(f"wrote {path}")
    return 0


#: The loops as the page names them.
LOOP_NAMES = {
    "fmu": "Python units, our master (fmu engine)",
    "direct": "the same classes without FMI (direct engine)",
    "fmu + sensor": "Python units with the sensor unit, our master",
    "python, our C host": "Python units, our C host",
    "native, our master (fmu engine)": "native units, our master (fmu engine)",
    "native, OMSimulator's stepping": "native units, OMSimulator's own stepping (`benchmarks/oms_host.c`, its C API)",
    "native, our C host": "native units, our C host",
}


def page_sections(scenario, loops, commands, natives) -> list[str]:
    """The measured factors as a Markdown section."""
    from irb140.model.parameters import SAMPLE_TIME

    factors = {k: v[1] for k, v in loops.items()} | natives
    rows = [
        [LOOP_NAMES[k], f"{SAMPLE_TIME / factors[k] * 1e6:.3g}", f"{factors[k]:.4g}×"]
        for k in LOOP_NAMES
        if k in factors
    ]
    text = (
        f"### Real-time factors ({scenario.stem}, the stepping loop, best of the repeats)\n\n"
        + table(["loop", f"µs per 4 ms step{TIMED}", f"real time{TIMED}"], rows)
        + "\n\n"
        + "\n".join(
            f"- {TIMED} The whole `irb140 simulate` command ({engine} engine: planning, building or finding the FMUs, "
            f"recording) took {seconds:.2f} s."
            for engine, seconds in commands.items()
        )
    )
    return [text]


if __name__ == "__main__":
    raise SystemExit(main())
