"""What ``simulate`` writes, read back against the master's in-memory result and the kinematics."""

from __future__ import annotations

import csv
import math

import pytest

from irb140.cli.cosim import RESULT_COLUMNS, SimOptions, simulate, summary, write_results
from irb140.model.kinematics import ik
from irb140.planning.plans import plan
from irb140.scenario import loads_scenario
from tests.conftest import SCENARIOS


@pytest.fixture(scope="module")
def run(fmu_dir):
    text = (SCENARIOS / "vc-r.toml").read_text()
    planned = plan(loads_scenario(text, "vc-r"))
    return simulate(text, planned, SimOptions(), fmu_dir), planned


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
