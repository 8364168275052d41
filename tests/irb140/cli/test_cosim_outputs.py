"""What ``simulate`` writes, read back against the master's in-memory result and the kinematics."""

from __future__ import annotations

import csv
import math

import pytest

from irb140.cosim import RESULT_COLUMNS, SimOptions, simulate_plan, summary, write_results
from irb140.model.kinematics import ik
from irb140.planning.plans import plan
from irb140.scenario import loads_scenario
from tests.helpers import SCENARIOS


@pytest.fixture(scope="module")
def run(fmu_dir):
    text = (SCENARIOS / "vc-r.toml").read_text()
    planned = plan(loads_scenario(text, "vc-r"))
    return simulate_plan(text, planned, SimOptions(), fmu_dir), planned


def test_results_csv_holds_the_masters_values_under_their_headers(run, tmp_path):
    sim, _ = run
    write_results(tmp_path, sim)
    with open(tmp_path / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(sim.result.rows)
    for name, source in RESULT_COLUMNS:
        expected = sim.result.column(source)
        got = [float(r[name]) for r in rows]
        assert got == [float(v) for v in expected], name  # repr round-trips: bit-identical
    with open(tmp_path / "recording.csv", newline="") as fh:
        reader = csv.reader(fh)
        assert next(reader) == list(sim.result.names)
        for line, row in zip(reader, sim.result.rows):
            assert [float(v) for v in line] == [float(v) for v in row]


def test_q0_is_the_inverse_kinematics_of_the_path_start_and_the_first_recorded_angles(run, tmp_path):
    sim, planned = run
    data = summary(sim, planned)
    seg = planned.segments[0].segment
    expected = ik(planned.segments[0].joint_path.params, seg.path.point(seg.s_start), seg.elbow)
    assert data["q0_rad"] == pytest.approx(expected, abs=1e-12)
    first = [sim.result.column(f"plant.q{i}")[0] for i in (1, 2, 3)]
    assert first == pytest.approx(expected, abs=1e-12)
    assert all(math.isfinite(v) for v in data["q0_rad"])


def test_the_torque_rate_off_reversals_leaves_out_the_steps_beside_a_reference_velocity_reversal():
    from types import SimpleNamespace

    from irb140.cosim import REVERSAL_GUARD, _peak_torque_rates

    step, n = 0.004, 40
    names = [f"controller.tau{i}" for i in (1, 2, 3)] + [f"trajectory.qd_ref{i}" for i in (1, 2, 3)]
    rows = []
    for k in range(n):
        qd1 = 1.0 - 0.1 * k  # joint 1 reverses between k = 10 (0.0 -> sign 0) and k = 11
        tau1 = 0.5 * k + (40.0 if k > 10 else 0.0)  # a 40 N m Coulomb step there, 0.5 N m per step elsewhere
        tau2 = 2.0 * k if k != 30 else 100.0  # joint 2 never reverses: its spike at k = 30 counts
        rows.append([tau1, tau2, 0.0, qd1, 1.0, 1.0])
    res = SimpleNamespace(names=names, rows=rows, step=step)
    everything = _peak_torque_rates(res)
    off = _peak_torque_rates(res, REVERSAL_GUARD)
    assert everything[0] == pytest.approx(40.5 / step)
    assert off[0] == pytest.approx(0.5 / step)  # only the ramp is left on joint 1
    assert off[1] == everything[1] == pytest.approx((100.0 - 58.0) / step)
    assert off[2] == everything[2] == 0.0
    res.names = names[:3] + ["other", "other", "other"]
    assert all(math.isnan(v) for v in _peak_torque_rates(res, REVERSAL_GUARD))
