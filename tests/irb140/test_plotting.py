"""Figures, read back from the matplotlib objects: axis labels with units, curves, colours, legends."""

from __future__ import annotations

import matplotlib
import matplotlib.colors as mcolors
import numpy as np
import pytest
from PIL import Image

from irb140 import plotting
from irb140.model.kinematics import fk_batch
from irb140.planning.plans import plan
from irb140.scenario import load_scenario
from irb140.sim.analysis import Trace
from tests.helpers import SCENARIOS

matplotlib.use("Agg")

JOINTS = [mcolors.to_rgba(c) for c in ("black", "tab:blue", "tab:green")]


def rgba(line) -> tuple:
    return mcolors.to_rgba(line.get_color())


def labelled(ax) -> dict:
    return {line.get_label(): line for line in ax.get_lines() if not line.get_label().startswith("_")}


def inside(inner, outer) -> bool:
    return (
        inner.x0 >= outer.x0 - 1e-9
        and inner.x1 <= outer.x1 + 1e-9
        and inner.y0 >= outer.y0 - 1e-9
        and inner.y1 <= outer.y1 + 1e-9
    )


@pytest.mark.parametrize("case, unit", [("hc-f", "rad"), ("sl-s", "m")])
def test_plan_figure_has_units_joint_colours_and_a_legend_clear_of_the_curves(case, unit):
    result = plan(load_scenario(SCENARIOS / f"{case}.toml"))
    fig = plotting.plan_figure(result, samples=200)
    ax, ratios = fig.axes
    assert ax.get_xlabel() == f"s, path coordinate ({unit})"
    assert ax.get_ylabel() == f"ds/dt ({unit}/s)"
    lines = labelled(ax)
    for j in range(3):
        assert rgba(lines[f"bound, joint {j + 1}"]) == JOINTS[j]
    (profile,) = [
        line for name, line in lines.items() if name.startswith(f"{result.scenario.name}: natural spline profile")
    ]
    assert np.allclose(profile.get_ydata(), result.segments[0].segment.profile(profile.get_xdata()))
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    assert legend.y1 <= ax.get_window_extent().y0  # below the axes, over no curve
    if case == "hc-f":  # the 8.5 % excess is marked where it is
        (mark,) = [line for name, line in lines.items() if name.startswith("exceeds joint 3 by 8.5%")]
        assert abs(abs(mark.get_xdata()[0]) - 2.1154) < 1e-3
    # The ratio panel: each joint's velocity ratio in its colour, its peak the bound check's.
    assert ratios.get_ylabel() == "ratio to its limit"
    panel = labelled(ratios)
    for j in range(3):
        assert rgba(panel[f"velocity {j + 1}"]) == JOINTS[j]
    peak = max(float(np.max(panel[f"velocity {j + 1}"].get_ydata())) for j in range(3))
    assert peak == pytest.approx(result.segments[0].bounds.max_ratio, rel=2e-3)
    assert list(panel["limit (1.0)"].get_ydata()) == [1.0, 1.0]
    matplotlib.pyplot.close(fig)


def _ratio_axes(fig):
    (ax,) = [ax for ax in fig.axes if ax.get_ylabel() == "ratio to its limit"]
    return ax


def test_the_ratio_panel_shows_the_limits_an_optimal_plan_rides():
    """An acceleration-limited plan: every family is drawn, none above 1, and the acceleration's
    peak at its limit (the planner's margin, 1e-5); a jerk-limited plan adds the jerk, at its limit."""
    for name, families, binding in (("hc-s", ("velocity", "acceleration"), "acceleration"),):
        result = plan(load_scenario(SCENARIOS.parent / "optimal" / f"{name}.toml"))
        fig = plotting.plan_figure(result, samples=400)
        panel = labelled(_ratio_axes(fig))
        for family in families:
            assert all(f"{family} {j}" in panel for j in (1, 2, 3))
        values = {k: float(np.max(v.get_ydata())) for k, v in panel.items() if k != "limit (1.0)"}
        assert max(values.values()) <= 1.0 + 1e-9
        assert max(v for k, v in values.items() if k.startswith(binding)) > 0.999
        matplotlib.pyplot.close(fig)
    smooth = plan(load_scenario(SCENARIOS.parent / "smooth" / "sl-s.toml"))
    fig = plotting.plan_figure(smooth, samples=400)
    panel = labelled(_ratio_axes(fig))
    assert max(float(np.max(panel[f"jerk {j}"].get_ydata())) for j in (1, 2, 3)) > 0.99
    matplotlib.pyplot.close(fig)


def test_a_compared_profile_is_drawn_where_the_legend_says():
    optimal = plan(load_scenario(SCENARIOS.parent / "optimal" / "hc-s.toml"))
    spline = plan(load_scenario(SCENARIOS / "hc-s.toml"))
    fig = plotting.plan_figure(optimal, samples=200, compare=spline)
    lines = labelled(fig.axes[0])
    # Each curve carries its scenario's name.
    assert optimal.scenario.name != spline.scenario.name
    (other,) = [
        line
        for name, line in lines.items()
        if name.startswith(f"{spline.scenario.name}: natural spline profile, T = 1.5593")
    ]
    assert [name for name in lines if name.startswith(f"{optimal.scenario.name}: time-optimal profile")]
    x = other.get_xdata()
    assert len(x) == 200 and x[0] == pytest.approx(-3.14159) and x[-1] == pytest.approx(3.14159)
    assert np.allclose(other.get_ydata(), spline.segments[0].segment.profile(x))
    matplotlib.pyplot.close(fig)


def _trace(result, n: int = 60) -> Trace:
    seg = result.segments[0]
    s = np.linspace(seg.segment.s_start, seg.segment.s_end, n)
    q_ref = np.array([seg.joint_path.q(v) for v in s])
    q = q_ref + 1e-3 * np.sin(np.arange(n))[:, None] * np.array([1.0, -0.5, 0.25])
    return Trace(time=0.004 * np.arange(n), q=q, q_ref=q_ref, s=s, segment=np.zeros(n, int), done=np.zeros(n, bool))


def test_simulation_figures_show_desired_and_obtained_and_the_error_in_joint_colours():
    result = plan(load_scenario(SCENARIOS / "hc-s.toml"))
    trace = _trace(result)
    figures = plotting.simulation_figures(trace, result.segments[0].joint_path.params, "hc-s")
    assert set(figures) == {"joints.png", "errors.png", "task_space.png"}
    angles, error = figures["joints.png"].axes
    lines = labelled(angles)
    for j in range(3):
        desired, obtained = lines[f"q{j + 1} desired"], lines[f"q{j + 1} obtained"]
        assert rgba(obtained)[:3] == JOINTS[j][:3] and rgba(desired)[:3] == JOINTS[j][:3]
        # Distinct styles: the desired band is wide and pale, the obtained line thin and opaque.
        assert desired.get_linewidth() >= 4 * obtained.get_linewidth() and desired.get_alpha() < 0.5
        assert np.allclose(desired.get_ydata(), trace.q_ref[:, j]) and np.allclose(obtained.get_ydata(), trace.q[:, j])
        assert np.allclose(labelled(error)[f"q{j + 1}"].get_ydata(), 1e3 * (trace.q[:, j] - trace.q_ref[:, j]))
        assert rgba(labelled(error)[f"q{j + 1}"]) == JOINTS[j]
    assert angles.get_ylabel() == "joint angle (rad)" and error.get_ylabel() == "q - Phi(Pr(q)) (mrad)"
    (ax,) = figures["errors.png"].axes
    assert [rgba(line) for line in ax.get_lines()] == JOINTS  # the same joint colours in every figure
    task, task_error = figures["task_space.png"].axes
    p = fk_batch(result.segments[0].joint_path.params, trace.q)
    assert np.allclose(labelled(task)["x obtained"].get_ydata(), p[:, 0])
    assert task.get_ylabel() == "tool position (m)" and task_error.get_ylabel() == "obtained - desired (mm)"
    tool_colours = {rgba(line) for line in task.get_lines()}
    assert not tool_colours & set(JOINTS)  # tool axes never in a joint's colour
    for fig in figures.values():
        matplotlib.pyplot.close(fig)


def test_the_sweep_figure_draws_one_line_per_value_of_the_second_key_with_units():
    rows = [
        {"a.radius": r, "a.speed": v, "period_s": 1.0 + r + v, "max_deviation_from_original_path_m": r / 10}
        for r in (0.02, 0.04, 0.08)
        for v in (0.5, 1.0)
    ]
    fig = plotting.sweep_figure(rows, ["a.radius", "a.speed"])
    (ax,) = fig.axes
    lines = labelled(ax)
    assert set(lines) == {"a.speed = 0.5", "a.speed = 1.0"}
    for v, line in ((0.5, lines["a.speed = 0.5"]), (1.0, lines["a.speed = 1.0"])):
        assert np.allclose(line.get_xdata(), [1.0 + r + v for r in (0.02, 0.04, 0.08)])
        assert np.allclose(line.get_ydata(), [r * 100 for r in (0.02, 0.04, 0.08)])  # mm
    assert ax.get_legend().get_title().get_text() == "a.speed (m/s)"
    assert "a.radius (m)" in ax.get_title()
    assert ax.get_xlabel() == "period (s)" and ax.get_ylabel() == "max deviation from the original path (mm)"
    matplotlib.pyplot.close(fig)


def test_the_animation_is_a_gif_of_the_arm_that_plays_in_real_time(tmp_path):
    result = plan(load_scenario(SCENARIOS / "sl-s.toml"))
    trace = _trace(result, n=101)  # 0.4 s
    out = plotting.animate_motion(trace, result.segments[0].joint_path.params, result, tmp_path / "motion.gif", fps=25)
    with Image.open(out) as gif:
        assert gif.format == "GIF" and gif.n_frames == 11  # 0.4 s at 25 frames/s, both ends included
        assert gif.info["duration"] == 40  # ms per frame


def test_an_empty_run_cannot_be_animated(tmp_path):
    from irb140.errors import IRB140Error

    result = plan(load_scenario(SCENARIOS / "sl-s.toml"))
    empty = Trace(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, int), np.zeros(0, bool))
    with pytest.raises(IRB140Error, match="no samples"):
        plotting.animate_motion(empty, result.segments[0].joint_path.params, result, tmp_path / "m.gif")
