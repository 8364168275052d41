"""The parts of ``irb140 reproduce``: each runs the shipped scenarios and returns a :class:`Section`.

Every part plans or simulates, measures, and states its differences from the thesis in
sentences computed from the numbers (nothing is typed in by hand but the thesis's own values,
from :mod:`irb140.reference`).
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

from irb140.cli.report import Gallery, Section, Table, flat_rows
from irb140.reference import (
    CASES,
    CHAPTER_6,
    CHAPTER_7,
    CHAPTER_7_RADII,
    EQ_4_57_PRINTED,
    PATHS,
    TABLE_5_1,
    TABLE_5_2,
    TRACKING_5_2,
)
from irb140.scenario import shipped_scenario_text

#: Chapter 6 keys -> shipped scenario files.
CHAPTER_6_FILES = {
    f"{a}+{b}/{kind}": f"chapter6/{a}-{b}-{kind}"
    for a, b in (("hc", "sl"), ("vc", "sl"), ("hc", "vc"))
    for kind in ("zero", "boundary")
}
CHAPTER_7_FILES = {f"r_t={r}": f"chapter7/hc-sl-rt{r}" for r in CHAPTER_7_RADII} | {
    "r_t=0.04/boundary": "chapter7/hc-sl-rt0.04-boundary"
}

#: Actuator torque limits (N m) of the Chapter 6 runs with limited actuators (the limits of the optimal study).
ACTUATOR_LIMITS = (300.0, 600.0, 150.0)

CASE_NAMES = tuple(f"{path}-{case}" for path in PATHS for case in CASES)


@dataclass(frozen=True)
class Run:
    """How the parts run: output folder (None: print only), engine, FMU folder, workers, cases."""

    out: pathlib.Path | None
    engine: str = "fmu"
    fmu_dir: pathlib.Path | None = None
    workers: int | None = None
    cases: tuple[str, ...] | None = None


def case_folder(key: str) -> str:
    """The output sub-folder of a case key (``hc+sl/zero`` -> ``hc+sl-zero``, ``r_t=0.04`` -> ``r_t0.04``)."""
    return key.replace("/", "-").replace("=", "")


def simulate_cases(
    files: dict,
    run: Run,
    folder: str | None,
    scenarios: str = "thesis",
    overrides: tuple = (),
    figures=("joints.png",),
) -> dict:
    """Simulate shipped scenarios (of ``scenarios/<scenarios>/``) by key; returns ``{key: (summary, planned)}``.

    With an output folder and ``folder``, each case's ``results.csv`` and ``recording.csv`` go to
    ``out/folder/<case>/``, with the figures the report shows: ``figures``, the files of
    :func:`irb140.plotting.plot_simulation` for every case, or ``{key: files}`` per case (each
    figure takes a quarter of a second to draw; ``irb140 simulate`` draws all of a case's).
    """
    from irb140.cosim import SimOptions, simulate_plan, summary, write_results
    from irb140.planning.plans import plan
    from irb140.scenario import loads_scenario

    results = {}
    for key, name in files.items():
        text = shipped_scenario_text(name, scenarios)
        planned = plan(loads_scenario(text, name))
        sim = simulate_plan(text, planned, SimOptions(engine=run.engine, overrides=overrides), run.fmu_dir)
        results[key] = (summary(sim, planned), planned)
        if run.out is not None and folder is not None:
            from irb140.plotting import plot_simulation

            case_dir = run.out / folder / case_folder(key)
            case_dir.mkdir(parents=True, exist_ok=True)
            write_results(case_dir, sim)
            only = figures.get(key, ()) if isinstance(figures, dict) else figures
            if only:  # the joints with their errors (Figs. 5.4, 5.6), the task space (5.5)
                plot_simulation(sim.trace, planned.segments[0].joint_path.params, key, case_dir, only=tuple(only))
    return results


def case_gallery(title: str, file_of) -> Gallery:
    return Gallery(
        title, list(CASES), [(path, [(f"{path}-{c}", file_of(f"{path}-{c}")) for c in CASES]) for path in PATHS]
    )


def pct(value: float, digits: int = 1) -> str:
    return f"{100 * value:+.{digits}f} %"


# -- Table 5.1 -------------------------------------------------------------------------------


def table_5_1(run: Run) -> Section:
    """Plan the twelve Table 5.1 cases: periods and the largest h / sd_max on the true path."""
    from irb140.planning.plans import plan
    from irb140.scenario import loads_scenario

    periods: dict = {path: {} for path in PATHS}
    bounds = {}
    for name in CASE_NAMES:
        path, case = name.split("-")
        result = plan(loads_scenario(shipped_scenario_text(name), name))
        periods[path][case] = result.period
        bounds[name] = result.segments[0].bounds
        if run.out is not None:
            from irb140.plotting import plot_plan

            plot_plan(result, run.out / f"plan-{name}.png")
    rows, csv_rows = [], []
    for name in CASE_NAMES:
        path, case = name.split("-")
        thesis, ours, b = TABLE_5_1[path][case], periods[path][case], bounds[name]
        mark = "**" if b.max_ratio > 1.0 else ""
        rows.append(
            [
                name,
                f"{thesis:.10f}",
                f"{ours:.10f}",
                f"{ours / thesis - 1:+.1e}",
                f"{mark}{b.max_ratio:.4f}{mark} (joint {b.joint}, s = {b.s:.4f})",
            ]
        )
        csv_rows.append([name, thesis, ours, ours / thesis - 1, b.max_ratio, b.joint, b.s])
    worst_rel = max(abs(periods[p][c] / TABLE_5_1[p][c] - 1) for p in PATHS for c in CASES)
    over = {n: b for n, b in bounds.items() if b.max_ratio > 1.0}
    notes = [f"Our planned periods agree with the thesis's to {worst_rel:.1e} (relative), the digits it prints."]
    if over:
        worst = max(over, key=lambda n: over[n].max_ratio)
        b = over[worst]
        within = [bounds[n].max_ratio for n in bounds if n not in over]
        sentence = (
            f"The thesis's {', '.join(sorted(over))} profiles exceed a joint's velocity bound on the true path, "
            f"by up to {100 * (b.max_ratio - 1):.1f} % ({worst}: joint {b.joint} at s = {b.s:.4f}): the thesis "
            "planned its horizontal-circle profiles against bound curves from its erroneous inverse kinematics "
            "(x - a1 in place of the radial reach sqrt(x^2 + y^2) - a1)"
        )
        if within:
            sentence += f"; the other profiles stay within their bounds (largest h/sd_max {max(within):.4f})"
        notes.append(sentence + ".")
    notes.append(
        f"Eq. 4.57 prints {EQ_4_57_PRINTED:.4f} s for sl-f; the points the thesis lists integrate to "
        f"{periods['sl']['f']:.5f} s, which its Maple appendix also gives (the table's value)."
    )
    return Section(
        "table5.1",
        "Table 5.1: planned periods",
        "The thesis's spline points (natural cubic splines, scipy), integrated as T = ∫ ds / h(s) over "
        "s ∈ [−3.14159, 3.14159] (circles) or [0.45, 0.65] m (line); the last column is the largest "
        "h(s)/ṡ_max(s) with the true inverse kinematics (above 1: the profile breaks a joint's limit).",
        periods,
        tables=[Table("", ["case", "thesis (s)", "ours (s)", "rel. diff", "max h/ṡ_max on the true path"], rows)],
        notes=notes,
        galleries=[case_gallery("Bound curves and profiles (Fig. 4.8)", lambda n: f"plan-{n}.png")] if run.out else [],
        csv={
            "table5.1.csv": (
                [
                    "case",
                    "thesis_period_s",
                    "our_period_s",
                    "relative_difference",
                    "max_bound_ratio",
                    "binding_joint",
                    "at_s",
                ],
                csv_rows,
            )
        },
    )


# -- Table 5.2 -------------------------------------------------------------------------------

TABLE_5_2_KEYS = (
    "period_s",
    "planned_period_s",
    "max_joint_error_rad",
    "max_task_error_m",
    "status",
    "completed",
    "as_planned",
    "peak_joint_speed_ratio",
    "real_time_factor",
)


def table_5_2(run: Run) -> Section:
    """Simulate the twelve single-segment cases in closed loop through the units."""
    runs = simulate_cases({name: name for name in CASE_NAMES}, run, "table5.2")
    results = {path: {} for path in PATHS}
    rows, csv_rows = [], []
    for name in CASE_NAMES:
        path, case = name.split("-")
        d = runs[name][0]
        results[path][case] = {k: d[k] for k in TABLE_5_2_KEYS}
        thesis = TABLE_5_2[path][case]
        rows.append(
            [
                name,
                f"{thesis:.2f}",
                f"{d['period_s']:.4f}",
                pct(d["period_s"] / thesis - 1),
                f"{d['planned_period_s']:.4f}",
                pct(d["period_s"] / d["planned_period_s"] - 1, 2),
                f"{d['max_joint_error_rad']:.1e}",
                f"{d['max_task_error_m'] * 1e3:.2g}",
                d["status"],
            ]
        )
        csv_rows.append(
            [
                name,
                thesis,
                d["period_s"],
                d["planned_period_s"],
                d["max_joint_error_rad"],
                d["max_task_error_m"],
                d["status"],
                d["real_time_factor"],
            ]
        )
    vs_plan = {n: runs[n][0]["period_s"] / runs[n][0]["planned_period_s"] - 1 for n in CASE_NAMES}
    zero = [n for n in CASE_NAMES if n[-1] in "sv"]
    boundary = [n for n in CASE_NAMES if n[-1] in "fr"]
    thesis_vs_plan = {n: TABLE_5_2[n[:2]][n[-1]] / TABLE_5_1[n[:2]][n[-1]] - 1 for n in CASE_NAMES}
    lowest = min(thesis_vs_plan, key=thesis_vs_plan.get)
    vs_thesis = [abs(runs[n][0]["period_s"] / TABLE_5_2[n[:2]][n[-1]] - 1) for n in CASE_NAMES]
    worst_error = max(CASE_NAMES, key=lambda n: runs[n][0]["max_joint_error_rad"])
    notes = [
        f"The zero-start cases (s, v) take their planned periods to within "
        f"{1e3 * max(abs(runs[n][0]['period_s'] - runs[n][0]['planned_period_s']) for n in zero):.2f} ms: "
        "within its phase window our reference follows the planned time law.",
        f"The boundary-start cases (f, r) take {100 * min(vs_plan[n] for n in boundary):.2f}–"
        f"{100 * max(vs_plan[n] for n in boundary):.2f} % longer than planned: the arm starts from rest, and "
        "reaching the boundary velocity costs v / 2a with the feedback's path acceleration bounded at 100 m/s².",
        f"The thesis's simulated periods run up to {-100 * thesis_vs_plan[lowest]:.1f} % below its own plans "
        f"({lowest}: {TABLE_5_2[lowest[:2]][lowest[-1]]:.2f} s against {TABLE_5_1[lowest[:2]][lowest[-1]]:.3f} s "
        "planned), so its arm did not follow the profiles it planned (plausibly its erroneous horizontal-circle "
        f"kinematics and its unstated hand-tuned gains); ours are within {100 * max(vs_thesis):.1f} % of Table 5.2.",
    ]
    over = [n for n in CASE_NAMES if runs[n][0]["status"] == "limits_exceeded"]
    if over:
        notes.append(
            f"{', '.join(over)} end limits_exceeded, as planned: on the true horizontal circle the thesis's splines "
            "ask a joint for more than its speed limit (erratum 1), and the arm follows them to "
            f"{min(runs[n][0]['peak_joint_speed_ratio'] for n in over):.3f}–"
            f"{max(runs[n][0]['peak_joint_speed_ratio'] for n in over):.3f} times it (a run counts as completed only "
            "within 1.05 times every limit)."
        )
    notes += [
        f"The largest joint error is {runs[worst_error][0]['max_joint_error_rad']:.1e} rad ({worst_error}, a start "
        f"from rest at boundary velocity); on hc-s it is {runs['hc-s'][0]['max_joint_error_rad']:.1e} rad, where "
        f"the thesis reports {TRACKING_5_2['hc-s']:.0e} rad.",
    ]
    return Section(
        "table5.2",
        "Table 5.2: simulated periods (closed loop at 4 ms)",
        f"The orbital-stabilising controller (5.9) with friction compensation closes the loop on the plant "
        f"({run.engine} engine), robot starting at rest on the path. The period is the time at which the arm "
        "and the planned time law have both reached the end of the path; the deviation is the tool's largest "
        "distance from the path.",
        results,
        tables=[
            Table(
                "",
                [
                    "case",
                    "thesis (s)",
                    "ours (s)",
                    "vs thesis",
                    "our plan (s)",
                    "vs plan",
                    "max |q − Φ(Pr q)| (rad)",
                    "deviation (mm)",
                    "status",
                ],
                rows,
            )
        ],
        notes=notes,
        galleries=[case_gallery("Joint angles and their errors (Fig. 5.4)", lambda n: f"table5.2/{n}/joints.png")]
        if run.out
        else [],
        csv={
            "table5.2.csv": (
                [
                    "case",
                    "thesis_period_s",
                    "our_period_s",
                    "our_planned_period_s",
                    "max_joint_error_rad",
                    "max_task_error_m",
                    "status",
                    "real_time_factor",
                ],
                csv_rows,
            )
        },
        failed=[f"{n} ({runs[n][0]['status']})" for n in CASE_NAMES if not runs[n][0]["as_planned"]],
    )


# -- Chapter 6 -------------------------------------------------------------------------------


def chapter_6(run: Run) -> Section:
    """Connected segments, with unlimited torque and with the actuators limited."""
    ch6 = simulate_cases(CHAPTER_6_FILES, run, "chapter6")
    limited = tuple(("plant", f"tau_max{i + 1}", repr(v)) for i, v in enumerate(ACTUATOR_LIMITS))
    ch6_limited = simulate_cases(CHAPTER_6_FILES, run, None, overrides=limited)
    results = {
        key: {
            "period_s": d["period_s"],
            "planned_period_s": d["planned_period_s"],
            "max_joint_error_rad": d["max_joint_error_rad"],
            "max_task_error_m": d["max_task_error_m"],
            "tracking_failed": d["tracking_failed"],
            "status": d["status"],
            "corner_angle_deg": d["connections"][0]["corner_angle_deg"],
            "peak_torque_Nm": d["peak_torque_Nm"],
            "as_planned": d["as_planned"],
            "actuator_limited": {
                k: ch6_limited[key][0][k]
                for k in ("status", "as_planned", "period_s", "max_joint_error_rad", "max_task_error_m")
            },
        }
        for key, (d, _) in ch6.items()
    }
    rows = [
        [
            key,
            f"{CHAPTER_6[key]['simulated']:.3f}",
            f"{r['period_s']:.4f}",
            f"{CHAPTER_6[key]['planned']:.3f}",
            f"{r['planned_period_s']:.4f}",
            f"{r['corner_angle_deg']:.0f}°",
            f"{r['max_joint_error_rad']:.1e}",
            r["status"],
            CHAPTER_6[key]["tracking"],
            f"{max(r['peak_torque_Nm']):.0f}",
            f"{r['actuator_limited']['status']} ({r['actuator_limited']['max_task_error_m'] * 1e3:.1f} mm)",
        ]
        for key, r in results.items()
    ]
    ours = [r["period_s"] / r["planned_period_s"] - 1 for r in results.values()]
    theirs = [CHAPTER_6[k]["simulated"] / CHAPTER_6[k]["planned"] - 1 for k in results]
    notes = [
        f"Our simulated periods sit {100 * min(ours):+.1f} to {100 * max(ours):+.1f} % from our plans; the "
        f"thesis's are {100 * -max(theirs):.0f}–{100 * -min(theirs):.0f} % below its plans, as in Table 5.2."
    ]
    corners = [k for k in results if k.endswith("/boundary") and results[k]["corner_angle_deg"] > 45.0]
    for key in corners:
        r = results[key]
        lim = r["actuator_limited"]
        notes.append(
            f"{key}: at boundary velocity through the {r['corner_angle_deg']:.0f}° corner our controller forces the "
            f"turn with {max(r['peak_torque_Nm']):.0f} N m on joint {1 + r['peak_torque_Nm'].index(max(r['peak_torque_Nm']))} "
            f"({r['status'].replace('_', ' ')}, {r['max_joint_error_rad']:.1e} rad); with the torques limited to "
            f"{'/'.join(f'{v:g}' for v in ACTUATOR_LIMITS)} N m it is {lim['status'].replace('_', ' ')} "
            f'({lim["max_task_error_m"] * 1e3:.0f} mm from the path), as the thesis\'s "{CHAPTER_6[key]["tracking"]}".'
        )
    smooth = [k for k in results if results[k]["corner_angle_deg"] < 1.0]
    if smooth:
        notes.append(
            f"The smooth connection ({', '.join(smooth)}) keeps its velocity: "
            + ", ".join(f"{k} {results[k]['status']} ({results[k]['max_joint_error_rad']:.1e} rad)" for k in smooth)
            + "."
        )
    header, csv_rows = flat_rows(results)
    return Section(
        "chapter6",
        "Chapter 6: connected segments",
        "Two segments joined end to end, zero velocity or boundary velocity through the connection "
        "(the thesis's s and v→r profiles); tracking counts as failed when a joint error exceeds 0.01 rad "
        f"(about 5 mm at the tool). The last column runs the same case with the plant's torques limited "
        f"to {' / '.join(f'{v:g}' for v in ACTUATOR_LIMITS)} N m.",
        results,
        tables=[
            Table(
                "",
                [
                    "case",
                    "thesis T (s)",
                    "ours T (s)",
                    "thesis plan (s)",
                    "our plan (s)",
                    "corner",
                    "max joint error (rad)",
                    "ours",
                    "thesis",
                    "peak |τ| (N m)",
                    "ours, torques limited",
                ],
                rows,
            )
        ],
        notes=notes,
        galleries=[
            Gallery(
                "Joint angles and their errors",
                [k.split("/")[1] for k in list(CHAPTER_6_FILES)[:2]],
                [
                    (
                        pair,
                        [
                            (f"{pair}/{kind}", f"chapter6/{case_folder(pair + '/' + kind)}/joints.png")
                            for kind in ("zero", "boundary")
                        ],
                    )
                    for pair in dict.fromkeys(k.split("/")[0] for k in CHAPTER_6_FILES)
                ],
            )
        ]
        if run.out
        else [],
        csv={"chapter6.csv": (header, csv_rows)},
        failed=[f"{k} ({r['status']})" for k, r in results.items() if _should_complete(k, r) and not r["as_planned"]]
        + [
            f"{k} with limited actuators ({r['actuator_limited']['status']})"
            for k, r in results.items()
            if _should_complete(k, r) and not r["actuator_limited"]["as_planned"]
        ],
    )


def _should_complete(key: str, result: dict) -> bool:
    """Every Chapter 6 case should run as planned but those that keep their velocity through a
    sharp corner: there the tool cannot follow (the thesis's point, and its tracking failures)."""
    return not (key.endswith("/boundary") and result["corner_angle_deg"] > 1.0)


# -- Chapter 7 -------------------------------------------------------------------------------


def chapter_7(run: Run, chapter6: dict | None = None) -> Section:
    """hc -> transition arc -> sl for the thesis's radii, and the deviation-period trade-off."""
    ch7 = simulate_cases(CHAPTER_7_FILES, run, "chapter7", figures={"r_t=0.04": ("task_space.png",)})
    results = {
        key: {
            "period_s": d["period_s"],
            "planned_period_s": d["planned_period_s"],
            "max_task_deviation_m": d["max_deviation_from_original_path_m"],
            "geometric_deviation_m": d["transitions"][0]["geometric_deviation_m"],
            "turn_deg": d["transitions"][0]["turn_deg"],
            "max_joint_error_rad": d["max_joint_error_rad"],
            "tracking_failed": d["tracking_failed"],
            "status": d["status"],
            "as_planned": d["as_planned"],
        }
        for key, (d, _) in ch7.items()
    }
    rows = []
    for key, r in results.items():
        ref = CHAPTER_7.get(key, {})
        rows.append(
            [
                key,
                f"{ref['simulated']:.4f}" if "simulated" in ref else "–",
                f"{r['period_s']:.4f}",
                f"{r['planned_period_s']:.4f}",
                f"≈ {ref['task_space_deviation_m'] * 1e3:.0f}" if "task_space_deviation_m" in ref else "–",
                f"{r['max_task_deviation_m'] * 1e3:.1f}",
                f"{r['geometric_deviation_m'] * 1e3:.1f}",
                f"{r['turn_deg']:.1f}°",
                f"{r['max_joint_error_rad']:.1e}",
                r["status"],
            ]
        )
    follow = max(abs(r["max_task_deviation_m"] - r["geometric_deviation_m"]) for r in results.values())
    r04 = results["r_t=0.04"]
    notes = [
        f"Our arcs are tangent to both the circle and the line (for r_t = 0.04 m it turns {r04['turn_deg']:.1f}°, "
        "where the thesis draws a quarter circle whose ends are not tangent to the circle); the tool follows "
        f"each arc within {follow * 1e3:.2f} mm, so our deviation is the arc's own: "
        f"{r04['max_task_deviation_m'] * 1e3:.1f} mm at r_t = 0.04 m against the thesis's ≈ "
        f"{CHAPTER_7['r_t=0.04']['task_space_deviation_m'] * 1e3:.0f} mm, which includes its tracking overshoot "
        '(the "crossover" of §7.2.2).',
        f"Our r_t = 0.04 m run takes {r04['period_s']:.4f} s, {pct(r04['period_s'] / CHAPTER_7['r_t=0.04']['simulated'] - 1)} "
        f"from the thesis's {CHAPTER_7['r_t=0.04']['simulated']:.4f} s, and {pct(r04['period_s'] / r04['planned_period_s'] - 1, 2)} "
        "from our plan: the thesis's arc is shorter than ours and its simulated periods run below its plans (Table 5.2).",
    ]
    if chapter6 and "hc+sl/zero" in chapter6:
        stop = chapter6["hc+sl/zero"]["period_s"]
        notes.append(
            f"Rounding the corner with r_t = 0.04 m is {stop - r04['period_s']:.2f} s faster than stopping "
            f"at it (hc+sl/zero, {stop:.4f} s), and tracks where keeping boundary velocity through the sharp "
            "corner fails under realistic torque limits (Chapter 6)."
        )
    radii = [k for k in results if "/" not in k]
    if run.out is not None:
        from irb140.plotting import plot_tradeoff

        plot_tradeoff(
            [float(k.split("=")[1]) for k in radii],
            [results[k]["period_s"] for k in radii],
            [results[k]["max_task_deviation_m"] for k in radii],
            run.out / "chapter7_tradeoff.png",
        )
    header, csv_rows = flat_rows(results)
    return Section(
        "chapter7",
        "Chapter 7: corner transitions (hc → arc → sl)",
        "Zero start, boundary velocity through the arc, zero end. Deviation: the traced tool path against the "
        'corner as written (Hausdorff-type); "arc vs corner": the same for the planned arc.',
        results,
        tables=[
            Table(
                "",
                [
                    "case",
                    "thesis T (s)",
                    "ours T (s)",
                    "our plan (s)",
                    "thesis deviation (mm)",
                    "our deviation (mm)",
                    "arc vs corner (mm)",
                    "arc turn",
                    "max joint error (rad)",
                    "status",
                ],
                rows,
            )
        ],
        notes=notes,
        figures=[
            ("Deviation from the corner against the period, per transition radius (§7.2.2)", "chapter7_tradeoff.png"),
            ("Tool position along hc → arc → sl, r_t = 0.04 m (Fig. 7.6)", "chapter7/r_t0.04/task_space.png"),
        ]
        if run.out
        else [],
        csv={"chapter7.csv": (header, csv_rows)},
        failed=[f"{k} ({r['status']})" for k, r in results.items() if not r["as_planned"]],
    )


# -- Time-optimal profiles -------------------------------------------------------------------
