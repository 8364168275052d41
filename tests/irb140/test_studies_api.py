"""The studies for scripts (``irb140.sweep``, ``irb140.robustness``), against single runs of the same
cases through ``irb140.simulate``: a study's row is the run of its case."""

from __future__ import annotations

import json

import numpy as np
import pytest

import irb140
from irb140.errors import IRB140Error
from irb140.study.uncertainty import draw, parse_uncertainty

RADIUS = "segments[0].transition.radius"
#: What a row and a single run report alike (times differ by the clock).
SAME = ("status", "period_s", "max_task_error_m", "max_joint_error_rad", "max_deviation_from_original_path_m", "steps")


def test_a_sweep_row_is_the_run_of_its_case(tmp_path, fmu_dir):
    study = irb140.sweep(
        "thesis/chapter7/hc-sl-rt0.04", {RADIUS: [0.03, 0.08]}, tmp_path, engine="direct", workers=1, fmu_dir=fmu_dir
    )
    assert study.kind == "sweep" and study.complete and study.exit_code == 0 and study.message == ""
    assert [r[RADIUS] for r in study.rows] == [0.03, 0.08]
    for row, shipped in zip(study.rows, ("hc-sl-rt0.03", "hc-sl-rt0.08")):
        single = irb140.simulate(f"thesis/chapter7/{shipped}", engine="direct", fmu_dir=fmu_dir).summary
        assert row["status"] == single["status"]
        for key in SAME[1:]:
            assert row[key] == pytest.approx(single[key], rel=1e-12), key
    frame = study.frame
    assert np.array_equal(frame[RADIUS], [0.03, 0.08]) and frame["as_planned"].all()
    assert frame["status"].tolist() == [r["status"] for r in study.rows]
    assert np.array_equal(study.column("period_s"), [r["period_s"] for r in study.rows])
    assert sum(study.summary["counts"].values()) == 2 and study.summary["csv"] == str(study.csv)
    assert (tmp_path / "sweep.png").is_file()
    # Resumed, nothing runs again and the rows are the same.
    again = irb140.sweep(
        "thesis/chapter7/hc-sl-rt0.04",
        [f"{RADIUS}=0.03,0.08"],
        tmp_path,
        engine="direct",
        workers=1,
        fmu_dir=fmu_dir,
        resume=True,
        plot=False,
    )
    assert again.summary["ran"] == 0 and again.summary["resumed"] == 2 and again.rows == study.rows


def test_a_robustness_row_is_the_run_of_its_sample(tmp_path, fmu_dir):
    table = {"payload": [0.0, 4.0], "inertia_scale": [0.9, 1.1]}
    study = irb140.robustness(
        "optimal/sl-s", tmp_path, samples=2, seed=7, uncertainty=table, engine="direct", workers=1, fmu_dir=fmu_dir
    )
    assert study.kind == "robustness" and study.complete and study.total == 2
    assert json.loads((tmp_path / "robustness.json").read_text()) == json.loads(json.dumps(study.summary))
    sample = draw(parse_uncertainty(table), 7, 1)
    row = study.rows[1]
    assert row["payload_kg"] == sample.payload and row["inertia_scale"] == sample.inertia_scale
    given = {f"{unit}.{name}": value for unit, name, value in sample.overrides()}
    single = irb140.simulate("optimal/sl-s", engine="direct", set=given, fmu_dir=fmu_dir).summary
    assert row["status"] == single["status"]
    for key in SAME[1:]:
        assert row[key] == pytest.approx(single[key], rel=1e-12), key
    assert study.summary["success_rate"] == 1.0 and study.exit_code == 0
    assert study.frame["payload_kg"].tolist() == [r["payload_kg"] for r in study.rows]


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda out: irb140.sweep("optimal/sl-s", {RADIUS: 0.03}, out), r"params\['segments.*0.03: expected a list"),
        (lambda out: irb140.sweep("optimal/sl-s", {"limits.qd_max": []}, out), "limits.qd_max.*no values"),
        (lambda out: irb140.sweep("optimal/sl-s", ["x"], out), "--param x: expected KEY=V1,V2"),
        (lambda out: irb140.sweep("optimal/sl-s", [f"{RADIUS}=1"], out, speed=2), "speed: not an option of the loop"),
        (lambda out: irb140.robustness("optimal/sl-s", out, samples=0), "samples = 0: must be a whole number"),
        (lambda out: irb140.robustness("optimal/sl-s", out, samples=2.5), "samples = 2.5"),
        (lambda out: irb140.robustness("optimal/sl-s", out, uncertainty="none.toml"), "'none.toml': not found"),
        (
            lambda out: irb140.robustness("optimal/sl-s", out, samples=1, set={"plant.payload": 1.0}),
            "set plant.payload: drawn by the study's uncertainty",
        ),
        (lambda out: irb140.robustness("no/such.toml", out), "no/such.toml.*file not found"),
    ],
)
def test_a_refused_study_is_one_line_and_writes_nothing(tmp_path, call, message):
    out = tmp_path / "study"
    with pytest.raises(IRB140Error, match=message) as err:
        call(out)
    assert "\n" not in str(err.value)
    assert not out.exists()
