"""Figures (matplotlib, Agg backend), imported only by the command line and reports."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb140.errors import IRB140Error  # noqa: E402
from irb140.planning.plans import Plan  # noqa: E402
from irb140.planning.profiles import bound_curve  # noqa: E402

#: Thesis colours for joints 1, 2, 3 (Fig. 4.8: black, blue, green), in every figure.
JOINT_COLOURS = ("black", "tab:blue", "tab:green")
#: Resolution of the PNG files (dots per inch): 800 x 640 pixels for a joints figure.
DPI = 100

#: Colours of the tool's x, y, z: distinct from the joints' so that no curve is mistaken for a joint.
TOOL_AXIS_COLOURS = ("tab:red", "tab:purple", "tab:orange")


def save(fig, file: str | pathlib.Path) -> pathlib.Path:
    """Save a figure as PNG and close it: laid out by its layout engine when it has one (one
    layout, one drawing), else cropped to what it draws.

    Raises
    ------
    IRB140Error
        When the file cannot be written.
    """
    out = pathlib.Path(file)
    try:
        fig.savefig(out, dpi=DPI, bbox_inches=None if fig.get_layout_engine() is not None else "tight")
    except (OSError, ValueError) as err:
        raise IRB140Error(f"cannot write plot {str(out)!r}: {err}") from None
    finally:
        plt.close(fig)
    return out


def _profile_label(seg) -> str:
    return f"{seg.segment.profile.label} profile"


def path_units(path) -> tuple[str, str]:
    """Units of a path's coordinate and of its path velocity: ``("rad", "rad/s")`` or ``("m", "m/s")``."""
    return ("rad", "rad/s") if path.kind == "circle" else ("m", "m/s")


#: Legend outside the axes, below them, so that it never hides a curve.
_LEGEND_BELOW = dict(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3, frameon=False)


def plan_figure(result: Plan, samples: int = 1500, compare: Plan | None = None):
    """The figure of :func:`plot_plan` (a matplotlib ``Figure``, not saved)."""
    smooth = [bool(getattr(getattr(seg.segment.profile, "limits", None), "smooth", False)) for seg in result.segments]
    heights = sum(([4.4, 3.2, 3.2] if sm else [4.4, 3.2] for sm in smooth), [])
    fig, all_axes = plt.subplots(
        len(heights),
        1,
        figsize=(8, sum(heights)),
        squeeze=False,
        gridspec_kw={"height_ratios": heights},
        layout="tight",
    )
    panels, row = [], 0
    for sm in smooth:
        panels.append((all_axes[row, 0], all_axes[row + 1, 0] if sm else None, all_axes[row + 1 + sm, 0]))
        row += 2 + sm
    names = _plan_names(result, compare)
    qd_max = result.scenario.limits.qd_max
    for k, ((ax, jerk_ax, ratio_ax), seg) in enumerate(zip(panels, result.segments)):
        other = compare.segments[k] if compare is not None else None
        if jerk_ax is not None:
            _plot_jerk(jerk_ax, seg, samples, other, names)
        s = np.linspace(seg.segment.s_start, seg.segment.s_end, samples)
        _plot_ratios(ratio_ax, seg, result.scenario.limits, s)
        bc = bound_curve(seg.joint_path, s, qd_max)
        h = seg.segment.profile(s)
        top = 1.8 * float(np.nanmax(np.minimum(bc.sd_max, 1e9)))
        for j in range(3):
            ax.plot(s, np.minimum(bc.per_joint[j], top), color=JOINT_COLOURS[j], label=f"bound, joint {j + 1}")
        ax.plot(s, h, "--", color="tab:red", label=f"{names[0]}: {_profile_label(seg)}, T = {seg.period:.4f} s")
        if other is not None:
            lo, hi = max(seg.segment.s_start, other.segment.s_start), min(seg.segment.s_end, other.segment.s_end)
            so = np.linspace(lo, hi, samples)
            ax.plot(
                so,
                other.segment.profile(so),
                ":",
                color="0.35",
                lw=1.6,
                label=f"{names[1]}: {_profile_label(other)}, T = {other.period:.4f} s",
            )
        b = seg.bounds
        if not b.feasible:
            ax.plot(
                [b.s],
                [float(seg.segment.profile(b.s))],
                "x",
                color="tab:red",
                ms=10,
                label=f"exceeds joint {b.joint} by {100 * (b.max_ratio - 1):.1f}% at s = {b.s:.3f}",
            )
        unit, speed = path_units(seg.segment.path)
        ax.set_ylim(0.0, top)
        ax.set_xlabel(f"s, path coordinate ({unit})")
        ax.set_ylabel(f"ds/dt ({speed})")
        ax.set_title(f"{result.scenario.name}, segment {k}: {seg.segment.path_label}")
        ax.grid(alpha=0.3)
        ax.legend(**_LEGEND_BELOW)
    return fig


def _plan_names(result: Plan, compare: Plan | None) -> tuple[str, str]:
    """The names the curves of a plan and of the one compared with it carry: their scenarios'."""
    first = result.scenario.name
    if compare is None:
        return first, ""
    second = compare.scenario.name
    return (first, second) if second != first else (f"{first} (plotted)", f"{second} (compared)")


#: Line style of each limit family in the ratio panel (joints in their colours, the tool's in its own).
_RATIO_STYLES = {
    "velocity": "-",
    "acceleration": "--",
    "torque": "-.",
    "jerk": ":",
    "torque rate": (0, (5, 1, 1, 1)),
    "tool speed": "-",
    "tool acceleration": "--",
}


def _ratio_limits(seg, limits):
    """The limits a segment's ratios are drawn against: the scenario's own (its margin undone: the
    true bounds), friction as the profile was planned; a spline has no jerk to check."""
    import dataclasses

    planned = getattr(seg.segment.profile, "limits", None)
    friction = planned.friction if planned is not None else True
    true = dataclasses.replace(limits, margin=1.0).planned(friction)
    if not hasattr(seg.segment.profile, "jerk"):
        true = dataclasses.replace(true, qddd_max=None, taud_max=None)
    return true


def _plot_ratios(ax, seg, limits, s: np.ndarray) -> None:
    """Each limit's ratio to its bound along s (1: at the limit), joints in their colours."""
    from irb140.planning.topp.limit_ratios import joint_ratios

    ratios = joint_ratios(seg.joint_path, seg.segment.profile, _ratio_limits(seg, limits), s)
    for name, values in ratios.items():
        family, _, joint = name.rpartition(" ")
        if joint.isdigit():
            colour = JOINT_COLOURS[int(joint) - 1]
        else:
            family, colour = name, TOOL_AXIS_COLOURS[0 if name == "tool speed" else 2]
        ax.plot(s, values, color=colour, ls=_RATIO_STYLES.get(family, "-"), lw=1.0, label=name)
    ax.axhline(1.0, color="0.45", lw=0.9, ls=(0, (4, 2)), zorder=0, label="limit (1.0)")
    unit, _ = path_units(seg.segment.path)
    top = max((float(np.nanmax(v)) for v in ratios.values()), default=1.0)
    ax.set_ylim(0.0, max(1.1, 1.05 * top))
    ax.set_xlabel(f"s, path coordinate ({unit})")
    ax.set_ylabel("ratio to its limit")
    ax.grid(alpha=0.3)
    ax.legend(**(_LEGEND_BELOW | {"ncol": 4}))


def _plot_jerk(ax, seg, samples: int, other=None, names: tuple[str, str] = ("", "")) -> None:
    """Path acceleration (left axis) and path jerk (right axis) of a jerk-limited profile along s."""
    prof = seg.segment.profile
    s = np.linspace(prof.s_start, prof.s_end, samples)
    unit, _ = path_units(seg.segment.path)
    ax.plot(s, prof.acceleration(s), color="tab:red", label="path acceleration")
    if other is not None and hasattr(other.segment.profile, "acceleration"):
        ax.plot(
            s,
            other.segment.profile.acceleration(s),
            ":",
            color="0.35",
            label=f"{names[1]}: {_profile_label(other)}, acceleration",
        )
    ax.set_ylabel(f"d²s/dt² ({unit}/s²)")
    ax.set_xlabel(f"s, path coordinate ({unit})")
    right = ax.twinx()
    right.plot(s, prof.jerk(s), color="tab:purple", lw=0.9, label="path jerk")
    right.set_ylabel(f"d³s/dt³ ({unit}/s³)")
    ax.grid(alpha=0.3)
    lines = ax.get_lines() + right.get_lines()
    ax.legend(lines, [line.get_label() for line in lines], **_LEGEND_BELOW)


def plot_plan(result: Plan, file: str | pathlib.Path, samples: int = 1500, compare: Plan | None = None) -> pathlib.Path:
    """Bound curve of each joint and the profile, per segment (like Fig. 4.8), with a panel of
    every limit's ratio to its bound along s beneath (and, jerk-limited, s̈ and the path jerk).

    Parameters
    ----------
    result : Plan
        Planned scenario.
    file : str or Path
        PNG file to write.
    samples : int
        Points per curve.
    compare : Plan, optional
        Another plan of the same paths (checked by the caller) whose profiles are drawn
        beside, over the part of each range the two share (e.g. the thesis spline beside the
        time-optimal profile); each curve is labelled with its scenario's name.

    Returns
    -------
    Path
        The written file.
    """
    return save(plan_figure(result, samples, compare), file)


def _tool_points(params, q: np.ndarray) -> np.ndarray:
    from irb140.model.kinematics import fk_batch

    return fk_batch(params, q) if len(q) else np.zeros((0, 3))


def _band_figure(t, desired, obtained, names, colours, ylabel: str, error_ylabel: str, title: str):
    """Desired (wide pale bands) and obtained (thin lines) over time, and their difference x 1000 below."""
    fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True, height_ratios=(3, 2), layout="tight")
    for k, (name, colour) in enumerate(zip(names, colours)):
        # Desired as a wide pale band, obtained as a thin line on it: both stay visible.
        ax.plot(t, desired[:, k], "-", color=colour, lw=6, alpha=0.25, label=f"{name} desired")
        ax.plot(t, obtained[:, k], "-", color=colour, lw=1.2, label=f"{name} obtained")
        ax_err.plot(t, 1e3 * (obtained[:, k] - desired[:, k]), color=colour, label=name)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.04), frameon=False)
    ax_err.set_xlabel("t (s)")
    ax_err.set_ylabel(error_ylabel)
    ax_err.grid(alpha=0.3)
    return fig


#: The files of :func:`plot_simulation`.
SIMULATION_FIGURES = ("joints.png", "errors.png", "task_space.png")


def simulation_figures(trace, params, name: str, only: tuple[str, ...] = SIMULATION_FIGURES) -> dict:
    """The figures of :func:`plot_simulation` named in ``only``, by file name (matplotlib ``Figure`` objects)."""
    t = trace.time
    figures = {}
    if "joints.png" in only:
        figures["joints.png"] = _band_figure(
            t,
            trace.q_ref,
            trace.q,
            [f"q{j + 1}" for j in range(3)],
            JOINT_COLOURS,
            "joint angle (rad)",
            "q - Phi(Pr(q)) (mrad)",
            f"{name}: joint angles, obtained (line) and desired Phi(Pr(q)) (band), cf. Fig. 5.4",
        )
    if "errors.png" in only:
        fig, ax = plt.subplots(figsize=(8, 4), layout="tight")
        for j in range(3):
            ax.plot(t, trace.q[:, j] - trace.q_ref[:, j], color=JOINT_COLOURS[j], label=f"y{j + 1} (joint {j + 1})")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("y = q - Phi(s) (rad)")
        ax.set_title(f"{name}: error vector, cf. Fig. 5.6")
        ax.grid(alpha=0.3)
        ax.legend()
        figures["errors.png"] = fig
    if "task_space.png" in only:
        figures["task_space.png"] = _band_figure(
            t,
            _tool_points(params, trace.q_ref),
            _tool_points(params, trace.q),
            list("xyz"),
            TOOL_AXIS_COLOURS,
            "tool position (m)",
            "obtained - desired (mm)",
            f"{name}: task space, obtained (line) and desired (band), cf. Fig. 5.5",
        )
    return figures


def plot_simulation(
    trace, params, name: str, out_dir: str | pathlib.Path, only: tuple[str, ...] = SIMULATION_FIGURES
) -> list[pathlib.Path]:
    """Figures like the thesis's Figs. 5.4-5.6: joints (with their errors), error vector, task space.

    Parameters
    ----------
    trace : irb140.sim.analysis.Trace
        Recorded signals.
    params : RobotParameters
        Robot, for the task-space curves.
    name : str
        Title prefix.
    out_dir : str or Path
        Folder for ``joints.png``, ``errors.png``, ``task_space.png``.
    only : tuple of str, optional
        Draw and write only these of the three files.

    Returns
    -------
    list of Path
    """
    out = pathlib.Path(out_dir)
    return [save(fig, out / file) for file, fig in simulation_figures(trace, params, name, only).items()]


def animate_motion(
    trace, params, result: Plan, file: str | pathlib.Path, fps: int = 25, max_frames: int = 250
) -> pathlib.Path:
    """A GIF of the arm following the path: the three links, the path and the tool's trace (3-D).

    Parameters
    ----------
    trace : irb140.sim.analysis.Trace
        Recorded joint angles (rad) at the 4 ms samples.
    params : RobotParameters
        Robot, for the link frames.
    result : Plan
        The plan, whose paths are drawn for reference.
    file : str or Path
        GIF file to write (matplotlib's Pillow writer).
    fps : int
        Frames per second of the GIF.
    max_frames : int
        At most this many frames; samples are skipped evenly to keep to it, and the GIF plays
        in real time when they allow (``fps`` frames per simulated second).

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    IRB140Error
        When there is nothing to draw or the file cannot be written.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    from irb140.model.kinematics import link_frames

    n = len(trace.time)
    if n == 0:
        raise IRB140Error("cannot animate a run with no samples")
    duration = float(trace.time[-1] - trace.time[0])
    frames = max(2, min(max_frames, int(round(duration * fps)) + 1))
    index = np.unique(np.linspace(0, n - 1, frames).round().astype(int))
    joints = np.array([[f[:3, 3] for f in link_frames(params, q)] for q in trace.q[index]])  # (k, 4, 3)
    tool = _tool_points(params, trace.q)
    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d")
    for seg in result.segments:
        s = np.linspace(seg.segment.s_start, seg.segment.s_end, 300)
        pts = seg.segment.path.derivatives_batch(s)[0]
        ax.plot(
            pts[:, 0],
            pts[:, 1],
            pts[:, 2],
            "--",
            color="0.6",
            lw=1,
            label="path" if seg is result.segments[0] else None,
        )
    everything = np.vstack([joints.reshape(-1, 3), tool])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) + 0.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(max(0.0, centre[2] - half), max(0.0, centre[2] - half) + 2 * half)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    links = [ax.plot([], [], [], "-o", color=JOINT_COLOURS[j], lw=4, ms=4, label=f"link {j + 1}")[0] for j in range(3)]
    trail = ax.plot([], [], [], "-", color="tab:red", lw=1.2, label="tool")[0]
    title = ax.set_title("")
    ax.legend(fontsize=8, loc="upper left")

    def draw(k: int):
        frame = joints[k]
        for j, line in enumerate(links):
            line.set_data_3d(frame[j : j + 2, 0], frame[j : j + 2, 1], frame[j : j + 2, 2])
        upto = tool[: index[k] + 1]
        trail.set_data_3d(upto[:, 0], upto[:, 1], upto[:, 2])
        title.set_text(f"{result.scenario.name}: t = {trace.time[index[k]]:.3f} s")
        return [*links, trail, title]

    animation = FuncAnimation(fig, draw, frames=len(index), blit=False)
    out = pathlib.Path(file)
    try:
        animation.save(out, writer=PillowWriter(fps=fps))
    except (OSError, ValueError) as err:
        raise IRB140Error(f"cannot write animation {str(out)!r}: {err}") from None
    finally:
        plt.close(fig)
    return out


def tradeoff_figure(values, periods, deviations, label: str = "transition radius r_t (m)"):
    """The figure of :func:`plot_tradeoff` (not saved)."""
    fig, ax = plt.subplots(figsize=(6, 4), layout="tight")
    ax.plot(periods, [1000 * d for d in deviations], "o-", color="tab:red")
    for v, p, d in zip(values, periods, deviations):
        ax.annotate(
            f"{v:g}" if isinstance(v, (int, float)) else str(v),
            (p, 1000 * d),
            textcoords="offset points",
            xytext=(5, 5),
        )
    ax.set_xlabel("period (s)")
    ax.set_ylabel("max deviation from the original path (mm)")
    ax.set_title(f"Trade-off over {label}")
    ax.grid(alpha=0.3)
    return fig


def plot_tradeoff(values, periods, deviations, file, label: str = "transition radius r_t (m)") -> pathlib.Path:
    """Deviation from the original path against the period, one point per parameter value (§7.2.2)."""
    return save(tradeoff_figure(values, periods, deviations, label), file)


def sweep_figure(rows: list[dict], keys: list[str]):
    """The figure of :func:`plot_sweep` (not saved)."""
    from irb140.study.grid import describe_key, format_value

    fig, ax = plt.subplots(figsize=(7, 4.6), layout="tight")
    first, others = keys[0], keys[1:]
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(format_value(row[k]) for k in others), []).append(row)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for g, (labels, members) in enumerate(groups.items()):
        members = sorted(members, key=lambda r: r["period_s"])
        periods = [r["period_s"] for r in members]
        deviations = [1000 * r["max_deviation_from_original_path_m"] for r in members]
        name = ", ".join(f"{k} = {v}" for k, v in zip(others, labels)) or None
        ax.plot(periods, deviations, "o-", color=colours[g % len(colours)], label=name)
        for r, p, d in zip(members, periods, deviations):
            ax.annotate(format_value(r[first]), (p, d), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xlabel("period (s)")
    ax.set_ylabel("max deviation from the original path (mm)")
    ax.set_title(f"Sweep: points labelled by {describe_key(first)}", fontsize=10)
    ax.grid(alpha=0.3)
    if others:
        ax.legend(
            title=", ".join(describe_key(k) for k in others),
            fontsize=8,
            title_fontsize=8,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.15),
            ncol=2,
            frameon=False,
        )
    return fig


def plot_sweep(rows: list[dict], keys: list[str], file) -> pathlib.Path:
    """Deviation from the original path against the period of a sweep's completed cases.

    One line per combination of the second and later keys, its points labelled with the first
    key's value (the thesis's §7.2.2 trade-off, over any grid).

    Parameters
    ----------
    rows : list of dict
        Completed cases, with their key values, ``period_s`` (s) and
        ``max_deviation_from_original_path_m`` (m).
    keys : list of str
        The swept scenario keys, in the order given.
    file : path
        PNG file.
    """
    return save(sweep_figure(rows, keys), file)


def plot_histograms(rows: list[dict], columns: list[tuple[str, str]], file, title: str = "") -> pathlib.Path:
    """One histogram per metric of a Monte Carlo study; runs that did not complete in red.

    Parameters
    ----------
    rows : list of dict
        One per sample, with the metrics and ``completed``.
    columns : list of (str, str)
        Metric key and axis label (with its unit).
    file : path
        PNG file.
    title : str
        Figure title.
    """
    fig, axes = plt.subplots(1, len(columns), figsize=(4.2 * len(columns), 3.6), squeeze=False, layout="tight")
    for ax, (key, label) in zip(axes[0], columns):
        done = [r[key] for r in rows if r.get(key) is not None and r.get("completed")]
        failed = [r[key] for r in rows if r.get(key) is not None and not r.get("completed")]
        values = done + failed
        bins = np.histogram_bin_edges(values, bins=30) if values else 10
        ax.hist(
            [done, failed],
            bins=bins,
            stacked=True,
            color=["tab:blue", "tab:red"],
            label=[f"completed ({len(done)})", f"not completed ({len(failed)})"],
        )
        ax.set_xlabel(label)
        ax.set_ylabel("samples")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return save(fig, file)


def plot_robustness(
    cases: list[str], perturbations: list[str], deviations: dict, statuses: dict, file: str | pathlib.Path
) -> pathlib.Path:
    """Deviation from the path per case and perturbation, one panel per controller.

    Parameters
    ----------
    cases, perturbations : list of str
        Rows and columns.
    deviations : dict
        ``{controller: {(case, perturbation): deviation in m}}``.
    statuses : dict
        ``{controller: {(case, perturbation): status}}``; a run that did not
        complete is framed in red.
    file : path
        PNG file.
    """
    controllers = list(deviations)
    fig, axes = plt.subplots(
        1, len(controllers), figsize=(5.5 * len(controllers), 0.32 * len(cases) + 2.2), squeeze=False, sharey=True
    )
    image = None
    for ax, controller in zip(axes[0], controllers):
        grid = np.full((len(cases), len(perturbations)), np.nan)
        for i, case in enumerate(cases):
            for j, label in enumerate(perturbations):
                value = deviations[controller].get((case, label))
                if value is not None and np.isfinite(value) and value > 0:
                    grid[i, j] = np.log10(value * 1e3)
        image = ax.imshow(grid, cmap="viridis", vmin=-3.0, vmax=2.0, aspect="auto")
        for i, case in enumerate(cases):
            for j, label in enumerate(perturbations):
                value = deviations[controller].get((case, label))
                status = statuses[controller].get((case, label), "")
                if value is not None and np.isfinite(value):
                    ax.text(
                        j,
                        i,
                        f"{value * 1e3:.2g}",
                        ha="center",
                        va="center",
                        fontsize=6,
                        color="white" if grid[i, j] < 0.5 else "black",
                    )
                if status != "completed":
                    ax.add_patch(
                        matplotlib.patches.Rectangle(
                            (j - 0.45, i - 0.42), 0.9, 0.84, fill=False, edgecolor="red", linewidth=1.6
                        )
                    )
        ax.set_xticks(range(len(perturbations)), perturbations, rotation=35, ha="right", fontsize=8)
        ax.set_yticks(range(len(cases)), cases, fontsize=7)
        ax.set_title(f"{controller} controller")
    fig.colorbar(image, ax=axes[0].tolist(), label="log10 max deviation from the path (mm)", shrink=0.8)
    fig.suptitle("Max task-space deviation from the path (mm); framed in red: the motion did not complete")
    return save(fig, file)
