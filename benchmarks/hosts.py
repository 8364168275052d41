"""The exported SSP packages in a second FMI tool (DNV's libcosim), beside our master.

For the thesis hc-s, vc-s, sl-s and the jerk-limited smooth/hc-s, each exported with the Jacobi
gains (the export's default, libcosim's algorithm), prints libcosim's run to the end of the path:
its steps, period against the planned one, the largest joint error to Φ(Pr(q)) and tool deviation
(the tests' metric, ``irb140.sim.analysis.metrics``), the largest difference from our master's
Jacobi run of the same package, and the stepping time of both hosts (best of ``--repeat``).
``tests/fmus/test_second_tool.py`` runs the same packages and compares its rows with the page
this writes (``--docs DIR``: ``DIR/bench-hosts.md``). Needs libcosimpy (the ``test`` extra).

    python benchmarks/hosts.py [--repeat K] [--docs docs/generated]
"""

from __future__ import annotations

import argparse
import pathlib
import tempfile
import time

import numpy as np
from doctables import TIMED, docs_argument, table, write

from irb140.scenario import SHIPPED

#: The packages' scenarios, as the page names them.
CASES = {
    "hc-s": SHIPPED / "thesis" / "hc-s.toml",
    "vc-s": SHIPPED / "thesis" / "vc-s.toml",
    "sl-s": SHIPPED / "thesis" / "sl-s.toml",
    "smooth/hc-s": SHIPPED / "smooth" / "hc-s.toml",
}
HEADER = [
    "case",
    "steps to the end",
    "period (s)",
    "planned (s)",
    "max |q − Φ(Pr q)| (rad)",
    "max tool deviation (mm)",
    "largest difference from our master (rad)",
    f"libcosim (µs per step){TIMED}",
    f"our master (µs per step){TIMED}",
]


#: The command that writes this benchmark's page of the docs.
COMMAND = "python benchmarks/hosts.py --docs docs/generated"


def run_in_libcosim(package: pathlib.Path, max_steps: int = 2000) -> tuple[np.ndarray, float]:
    """Load a package with ``CosimExecution.from_ssp_file`` (its own 4 ms annotation) and step to the
    end of the path: rows of (t, q1..3, q_ref1..3, s, s_ref, segment, done), and the stepping loop's
    wall time (s; loading and instantiating left out, as our master's ``wall_time_s`` does)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(package))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for n, i in index.items()}
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)

    def real(unit, names):
        return observer.last_real_values(index[unit], [refs[unit][n] for n in names])

    rows, done = [], False
    t0 = time.perf_counter()
    while not done and len(rows) < max_steps:
        assert ex.step(1)
        done = observer.last_boolean_values(index["trajectory"], [refs["trajectory"]["done"]])[0]
        segment = observer.last_integer_values(index["trajectory"], [refs["trajectory"]["segment"]])[0]
        rows.append(
            (
                ex.status().current_time * 1e-9,
                *real("plant", ["q1", "q2", "q3"]),
                *real("trajectory", ["q_ref1", "q_ref2", "q_ref3", "s", "s_ref"]),
                segment,
                done,
            )
        )
    return np.array(rows, dtype=float), time.perf_counter() - t0


def compare(package: pathlib.Path, work: pathlib.Path, repeat: int = 0) -> tuple[list[str], dict]:
    """libcosim's run of ``package`` beside our master's Jacobi run: the page's row (the case name
    left to the caller) and the pieces the test checks (``trace``, ``metrics``, ``planned``,
    ``difference``)."""
    from irb140.packages import load_package
    from irb140.sim.analysis import Trace, metrics
    from irb140_orchestrator import run, system_from_dict

    data, loop = run_in_libcosim(package)
    for _ in range(repeat - 1):
        loop = min(loop, run_in_libcosim(package)[1])
    t_cosim = loop / len(data)
    system, planned, _ = load_package(package, work, "fmu")
    trace = Trace(
        time=data[:, 0],
        q=data[:, 1:4],
        q_ref=data[:, 4:7],
        s=data[:, 7],
        segment=data[:, 9].astype(int),
        done=data[:, 10] > 0.5,
        s_ref=data[:, 8],
    )
    m = metrics(trace, planned)
    spec = system_from_dict(system)
    ours = run(spec, engine="fmu")
    t_ours = ours.wall_time_s / ours.steps
    for _ in range(repeat - 1):
        again = run(spec, engine="fmu")
        t_ours = min(t_ours, again.wall_time_s / again.steps)
    col = {n: k for k, n in enumerate(ours.names)}
    q = np.array([[row[col[f"plant.q{i}"]] for i in (1, 2, 3)] for row in ours.rows])
    n = min(len(q) - 1, len(data))
    difference = float(np.max(np.abs(q[1 : n + 1] - data[:n, 1:4])))
    row = [
        str(len(data)),
        f"{m.period:.4f}",
        f"{planned.period:.4f}",
        f"{m.max_joint_error:.2e}",
        f"{m.max_task_error * 1e3:.2g}",
        f"{difference:.0e}",  # the libm's last bits: the test checks a bound
        f"{t_cosim * 1e6:.0f}",
        f"{t_ours * 1e6:.0f}",
    ]
    return row, {"trace": trace, "metrics": m, "planned": planned, "difference": difference, "ours_steps": n}


def export_all(out: pathlib.Path, fmu_dir: pathlib.Path | None, native: bool = False) -> dict[str, pathlib.Path]:
    """The cases exported as SSP packages with the Jacobi gains."""
    from irb140.cosim import SimOptions
    from irb140.packages import export

    made = {}
    for name, file in CASES.items():  # a folder each: hc-s and smooth/hc-s are both hc-s.ssp
        folder = out / name.replace("/", "-")
        folder.mkdir(parents=True, exist_ok=True)
        made[name] = export(file, SimOptions(mode="jacobi", native=native), folder, fmu_dir)[0]
    return made


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timing runs, the best is kept")
    docs_argument(parser)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        for name, package in export_all(work / "ssp", work / "fmus").items():
            cells, _ = compare(package, work / name.replace("/", "-"), args.repeat)
            rows.append([name, *cells])
    text = (
        "### The packages in libcosim, Jacobi gains\n\n"
        "Joint errors are to Φ(Pr(q)); the difference is from our master's Jacobi run of the same package, "
        "sample by sample (libcosim's nanosecond clock makes its step lengths differ from 0.004 s in the last "
        "bits).\n\n" + table(HEADER, rows)
    )
    print(text)
    if args.docs:
        print(f"wrote {write(args.docs, 'hosts', COMMAND, [text])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
