"""Where our time-optimal planner loses its period error: per interval, by the limit that binds it.

For each case of ``topp_fair.py`` (hc, vc, sl with q'' <= 20 rad/s^2, hc under torque limits), the
default plan on N intervals is compared interval by interval with a plan on ``--fine`` times as
many: the time each spends on the same stretch of path, ``T_N(s_i, s_i+1) - T_ref(s_i, s_i+1)``,
as a share of the whole period. The intervals are grouped by what binds them in the plan
(``switches._view``, the classification the shape passes use):

* ``velocity``: x rides a joint velocity limit (a bound on x alone);
* ``accelerating`` / ``braking``: an upper / lower bound on sdd (acceleration or torque);
* ``unbound``: no row of the interval binds (between two arcs, or at a singular point);
* ``switch``: an interval next to one bound by another limit (where sdd has a kink).

The first column is the period error against that finer plan (on sl, whose error at 200 intervals
is 2.6e-8 against the Richardson reference of ``topp_fair.py``, this is the finer plan's own).

It also counts the gridpoints of velocity-limited intervals that lie below the velocity limit by
more than 1e-4 of it. The velocity rows between sub-samples (the tangents' intersection, exact for
x linear between sub-samples) hold x below a limit it rides by the limit's sag there; on hc under
torque limits at 200 intervals every other gridpoint of the velocity arcs sits 1.3e-3 below it,
and those intervals hold 1.2e-4 of the 2.0e-4 period error (see the closing note of 2026-12-17).

    python benchmarks/topp_error_map.py [--intervals N] [--fine K] [--top M]
"""

from __future__ import annotations

import argparse
import logging
import pathlib
import sys

import numpy as np

from irb140 import IRB140
from irb140.path.joint_path import JointPath
from irb140.path.paths import preset
from irb140.planning.topp import switches
from irb140.planning.topp.optimal import DEFAULT_INTERVALS, DEFAULT_SUBDIVISIONS, solve
from irb140.planning.topp.reachability import stage_rows

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from topp_fair import CASES  # noqa: E402

GROUPS = ("velocity", "accelerating", "braking", "unbound", "switch")
#: A velocity-limited gridpoint counts as below its limit beyond this fraction of it.
BELOW = 1e-4


def groups(limit: np.ndarray, kind: np.ndarray) -> np.ndarray:
    """Each interval's group (an index into :data:`GROUPS`) from its binding limit and kind."""
    out = np.where(limit < 0, 3, np.select([kind == 0, kind > 0], [0, 1], 2))
    change = np.zeros(len(limit), dtype=bool)
    change[1:] |= limit[1:] != limit[:-1]
    change[:-1] |= limit[1:] != limit[:-1]
    return np.where(change & (limit >= 0), 4, out)


def error_map(jp: JointPath, s_range, limits, intervals: int, fine: int):
    """Per-interval period differences (shares of the reference period), the groups, and the
    number of velocity-limited gridpoints below their limit (of how many)."""
    plan = solve(jp, s_range, limits, "zero", "zero", intervals=intervals)
    ref = solve(jp, s_range, limits, "zero", "zero", intervals=intervals * fine)
    total = ref.period()
    g = np.asarray(plan.grid)
    diff = np.array([plan.period(a, b) - ref.period(a, b) for a, b in zip(g[:-1], g[1:])]) / total
    x = np.asarray(plan.x)
    w = np.zeros(len(g) - 1) if plan.w is None else np.asarray(plan.w)
    v = np.zeros(len(g) - 1) if plan.v is None else np.asarray(plan.v)
    rows = stage_rows(jp, g, DEFAULT_SUBDIVISIONS, limits)
    view = switches._view(rows, x, w, v)
    group = groups(view.limit, view.kind)
    # On a velocity-limited interval the envelope is the least bound on x alone: at its first sample.
    bound_x = switches._envelopes(view, view.xs)[:, 0]
    on_velocity = np.nonzero(view.kind == 0)[0]
    on_velocity = on_velocity[view.limit[on_velocity] >= 0]
    below = int(np.sum(x[on_velocity] < (1.0 - BELOW) * bound_x[on_velocity]))
    return plan.period() / total - 1.0, diff, group, g, below, len(on_velocity)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, default=DEFAULT_INTERVALS)
    parser.add_argument("--fine", type=int, default=16, help="the reference plan has this many times the intervals")
    parser.add_argument("--top", type=int, default=8, help="intervals listed per case, largest error first")
    args = parser.parse_args()
    logging.disable(logging.WARNING)
    robot = IRB140()
    print(
        f"period error on {args.intervals} intervals against {args.intervals * args.fine}, by what binds each interval"
    )
    print(
        f"  {'case':10s} {'vs fine':>10s} "
        + " ".join(f"{name:>12s}" for name in GROUPS)
        + f" {'velocity gridpoints below the limit':>36s}"
    )
    details = []
    for label, (name, s_range, limits) in CASES.items():
        jp = JointPath(robot.params, preset(name))
        err, diff, group, g, below, on_velocity = error_map(jp, s_range, limits, args.intervals, args.fine)
        shares = [diff[group == k].sum() for k in range(len(GROUPS))]
        print(
            f"  {label:10s} {err:10.2e} "
            + " ".join(f"{s:12.2e}" for s in shares)
            + f" {f'{below} of {on_velocity}':>36s}"
        )
        details.append((label, diff, group, g))
    for label, diff, group, g in details:
        print(f"{label}: the {args.top} intervals with the largest error (share of the period)")
        for i in np.argsort(-np.abs(diff))[: args.top]:
            print(f"    {i:4d}  s = [{g[i]:+.4f}, {g[i + 1]:+.4f}]  {GROUPS[group[i]]:12s} {diff[i]:+.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
