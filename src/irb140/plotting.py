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

#: Thesis colours for joints 1, 2, 3 (Fig. 4.8: black, blue, green).
JOINT_COLOURS = ("black", "tab:blue", "tab:green")


def save(fig, file: str | pathlib.Path) -> pathlib.Path:
    """Save a figure as PNG and close it.

    Raises
    ------
    IRB140Error
        When the file cannot be written.
    """
    out = pathlib.Path(file)
    try:
        fig.savefig(out, dpi=120, bbox_inches="tight")
    except (OSError, ValueError) as err:
        raise IRB140Error(f"cannot write plot {str(out)!r}: {err}") from None
    finally:
        plt.close(fig)
    return out


def _profile_label(seg) -> str:
    kind = seg.segment.profile.interpolant
    return "time-optimal profile" if kind == "optimal" else f"profile ({kind} spline)"


def plot_plan(result: Plan, file: str | pathlib.Path, samples: int = 1500, compare: Plan | None = None) -> pathlib.Path:
    """Bound curve of each joint and the profile, per segment (like Fig. 4.8).

    Parameters
    ----------
    result : Plan
        Planned scenario.
    file : str or Path
        PNG file to write.
    samples : int
        Points per curve.
    compare : Plan, optional
        Another plan of the same segments whose profiles are drawn beside (e.g. the thesis spline
        beside the time-optimal profile).

    Returns
    -------
    Path
        The written file.
    """
    n = len(result.segments)
    fig, axes = plt.subplots(n, 1, figsize=(8, 3.6 * n), squeeze=False)
    qd_max = result.scenario.limits.qd_max
    for ax, seg in zip(axes[:, 0], result.segments):
        s = np.linspace(seg.segment.s_start, seg.segment.s_end, samples)
        bc = bound_curve(seg.joint_path, s, qd_max)
        h = seg.segment.profile(s)
        top = 1.8 * float(np.nanmax(np.minimum(bc.sd_max, 1e9)))
        for j in range(3):
            ax.plot(s, np.minimum(bc.per_joint[j], top), color=JOINT_COLOURS[j], label=f"bound, joint {j + 1}")
        ax.plot(s, h, "r--", label=_profile_label(seg))
        if compare is not None:
            other = compare.segments[result.segments.index(seg)]
            ax.plot(s, other.segment.profile(s), ":", color="0.35", label=f"{_profile_label(other)}, T = {other.period:.4f} s")
        b = seg.bounds
        if not b.feasible:
            ax.plot([b.s], [float(seg.segment.profile(b.s))], "rx", ms=10,
                    label=f"exceeds joint {b.joint} by {100 * (b.max_ratio - 1):.1f}% at s={b.s:.3f}")
        ax.set_ylim(0.0, top)
        ax.set_xlabel("s (path coordinate)")
        ax.set_ylabel("ds/dt")
        ax.set_title(f"{result.scenario.name}, segment {result.segments.index(seg)}: {seg.segment.path_label}, "
                     f"T = {seg.period:.4f} s")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper center", ncol=3, framealpha=0.9)
    fig.tight_layout()
    return save(fig, file)


def plot_simulation(trace, params, name: str, out_dir: str | pathlib.Path) -> list[pathlib.Path]:
    """Figures like the thesis's Figs. 5.4-5.6: joints, error vector, task space.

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

    Returns
    -------
    list of Path
    """
    from irb140.model.kinematics import fk

    out = pathlib.Path(out_dir)
    t = trace.time
    files = []
    fig, ax = plt.subplots(figsize=(8, 4))
    for j in range(3):
        ax.plot(t, trace.q[:, j], color=JOINT_COLOURS[j], label=f"q{j + 1}")
        ax.plot(t, trace.q_ref[:, j], "--", color=JOINT_COLOURS[j], alpha=0.7)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("joint angle (rad)")
    ax.set_title(f"{name}: obtained (solid) and desired Phi(Pr(q)) (dashed), cf. Fig. 5.4")
    ax.grid(alpha=0.3)
    ax.legend()
    files.append(save(fig, out / "joints.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    for j, colour in enumerate(("tab:red", "tab:blue", "black")):
        ax.plot(t, trace.q[:, j] - trace.q_ref[:, j], color=colour, label=f"y{j + 1}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("y = q - Phi(s) (rad)")
    ax.set_title(f"{name}: error vector, cf. Fig. 5.6")
    ax.grid(alpha=0.3)
    ax.legend()
    files.append(save(fig, out / "errors.png"))

    p = np.array([fk(params, tuple(q)) for q in trace.q]) if len(t) else np.zeros((0, 3))
    pr = np.array([fk(params, tuple(q)) for q in trace.q_ref]) if len(t) else np.zeros((0, 3))
    fig, ax = plt.subplots(figsize=(8, 4))
    for k, (lab, colour) in enumerate((("x", "tab:red"), ("y", "tab:blue"), ("z", "black"))):
        ax.plot(t, p[:, k], color=colour, label=lab)
        ax.plot(t, pr[:, k], "--", color=colour, alpha=0.7)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tool position (m)")
    ax.set_title(f"{name}: task space, obtained (solid) and desired (dashed), cf. Fig. 5.5")
    ax.grid(alpha=0.3)
    ax.legend()
    files.append(save(fig, out / "task_space.png"))
    return files


def plot_tradeoff(values, periods, deviations, file, label: str = "transition radius r_t (m)") -> pathlib.Path:
    """Deviation from the original path against the period, one point per parameter value (§7.2.2)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(periods, [1000 * d for d in deviations], "o-", color="tab:blue")
    for v, p, d in zip(values, periods, deviations):
        ax.annotate(f"{v:g}" if isinstance(v, (int, float)) else str(v), (p, 1000 * d), textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel("period (s)")
    ax.set_ylabel("max deviation from the original path (mm)")
    ax.set_title(f"Trade-off over {label}")
    ax.grid(alpha=0.3)
    return save(fig, file)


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
    fig, axes = plt.subplots(1, len(columns), figsize=(4.2 * len(columns), 3.6), squeeze=False)
    for ax, (key, label) in zip(axes[0], columns):
        done = [r[key] for r in rows if r.get(key) is not None and r.get("completed")]
        failed = [r[key] for r in rows if r.get(key) is not None and not r.get("completed")]
        values = done + failed
        bins = np.histogram_bin_edges(values, bins=30) if values else 10
        ax.hist([done, failed], bins=bins, stacked=True, color=["tab:blue", "tab:red"],
                label=[f"completed ({len(done)})", f"not completed ({len(failed)})"])
        ax.set_xlabel(label)
        ax.set_ylabel("samples")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save(fig, file)


def plot_robustness(cases: list[str], perturbations: list[str], deviations: dict, statuses: dict,
                    file: str | pathlib.Path) -> pathlib.Path:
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
    fig, axes = plt.subplots(1, len(controllers), figsize=(5.5 * len(controllers), 0.32 * len(cases) + 2.2),
                             squeeze=False, sharey=True)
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
                    ax.text(j, i, f"{value * 1e3:.2g}", ha="center", va="center", fontsize=6,
                            color="white" if grid[i, j] < 0.5 else "black")
                if status != "completed":
                    ax.add_patch(matplotlib.patches.Rectangle((j - 0.45, i - 0.42), 0.9, 0.84, fill=False,
                                                              edgecolor="red", linewidth=1.6))
        ax.set_xticks(range(len(perturbations)), perturbations, rotation=35, ha="right", fontsize=8)
        ax.set_yticks(range(len(cases)), cases, fontsize=7)
        ax.set_title(f"{controller} controller")
    fig.colorbar(image, ax=axes[0].tolist(), label="log10 max deviation from the path (mm)", shrink=0.8)
    fig.suptitle("Max task-space deviation from the path (mm); framed in red: the motion did not complete")
    return save(fig, file)
