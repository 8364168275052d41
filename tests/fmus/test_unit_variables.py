"""Each unit declares exactly the interface the README documents: names, causality, type and unit."""

from __future__ import annotations

import pytest
from fmpy import read_model_description


def three(stem: str, type_: str = "Real", unit: str | None = None, sep: str = "") -> dict:
    return {f"{stem}{sep}{i}": (type_, unit) for i in (1, 2, 3)}


JOINT_STATE = three("q", unit="rad") | three("qd", unit="rad/s")
REFERENCE = three("q_ref", unit="rad") | three("qd_ref", unit="rad/s") | three("qdd_ref", unit="rad/s2")
FEEDFORWARD = three("q_ff", unit="rad") | three("qd_ff", unit="rad/s") | three("qdd_ff", unit="rad/s2")

#: The contract (README, "Variable names are the contract"): causality -> name -> (type, unit).
CONTRACT = {
    "plant": {
        "input": three("tau", unit="N.m"),
        "output": JOINT_STATE
        | three("tau_applied", unit="N.m")
        | {"at_limit": ("Boolean", None), "limit_joint": ("Integer", None)},
        "parameter": three("q0", unit="rad", sep="_")
        | three("qd0", unit="rad/s", sep="_")
        | {"friction": ("Boolean", None)}
        | three("coulomb", unit="N.m")
        | three("viscous", unit="N.m.s/rad")
        | three("tau_max", unit="N.m")
        | {"inertia_scale": ("Real", "1")}
        | three("mass_scale", unit="1")
        | {"payload": ("Real", "kg"), "joint_limits": ("Boolean", None)}
        | three("q_min", unit="rad")
        | three("q_max", unit="rad")
        | {"substeps": ("Integer", None)},
    },
    "sensor": {
        "input": JOINT_STATE,
        "output": three("q_meas", unit="rad") | three("qd_meas", unit="rad/s"),
        "parameter": {
            "resolution": ("Real", "rad"),
            "noise_q": ("Real", "rad"),
            "noise_qd": ("Real", "rad/s"),
            "seed": ("Integer", None),
            "differenced": ("Boolean", None),
            "delay_steps": ("Integer", None),
            "timing": ("Integer", None),
        },
    },
    "trajectory": {
        "input": JOINT_STATE,
        "output": REFERENCE
        | FEEDFORWARD
        | {
            "s": ("Real", "1"),
            "s_ref": ("Real", "1"),
            "sd": ("Real", "1/s"),
            "segment": ("Integer", None),
            "done": ("Boolean", None),
        },
        "parameter": {
            "scenario": ("String", None),
            "scenario_file": ("String", None),
            "phase_window": ("Real", "m"),
            "lead_steps": ("Integer", None),
            "timing": ("Integer", None),
        },
    },
    "controller": {
        "input": JOINT_STATE | REFERENCE | FEEDFORWARD,
        "output": three("tau", unit="N.m") | {"payload_estimate": ("Real", "kg")},
        "parameter": {"friction_compensation": ("Boolean", None), "model_scale": ("Real", "1")}
        | three("wp", unit="1/s2")
        | three("wd", unit="1/s")
        | three("wi", unit="1/s3")
        | {
            "timing": ("Integer", None),
            "delay_steps": ("Integer", None),
            "integral_max": ("Real", "rad/s2"),
            "tangential_max": ("Real", "m/s2"),
            "position_filter": ("Real", "1"),
            "payload": ("Real", "kg"),
            "payload_window": ("Real", "s"),
        }
        | three("tau_max", unit="N.m"),
    },
    "pd_controller": {
        "input": JOINT_STATE | REFERENCE | FEEDFORWARD,
        "output": three("tau", unit="N.m"),
        "parameter": {"friction_compensation": ("Boolean", None), "model_scale": ("Real", "1")}
        | three("kp", unit="N.m/rad")
        | three("kd", unit="N.m.s/rad")
        | {"timing": ("Integer", None)},
    },
}


@pytest.mark.parametrize("unit", sorted(CONTRACT))
def test_each_unit_declares_exactly_its_documented_variables(fmu_dir, unit):
    md = read_model_description(str(fmu_dir / f"{unit}.fmu"))
    declared: dict = {}
    for v in md.modelVariables:
        declared.setdefault(v.causality, {})[v.name] = (v.type, v.unit)
    assert set(declared) == set(CONTRACT[unit]), unit  # no local, independent or calculated extras
    for causality, expected in CONTRACT[unit].items():
        assert declared[causality] == expected, (unit, causality)
    for v in md.modelVariables:  # FMI 2.0: inputs continuous or discrete, parameters fixed or tunable
        if v.causality == "parameter":
            assert v.variability in ("fixed", "tunable"), v.name
            assert v.start is not None, v.name  # a parameter has a start value
        if v.causality == "output":
            assert v.initial in (None, "calculated"), v.name
