"""FMI 2.0 co-simulation unit: the IRB140 arm (thesis Appendix C, the S-function block).

Inputs ``tau1..3`` (N m), held over each communication step. Outputs
``q1..3`` (rad), ``qd1..3`` (rad/s): the state at the unit's present time
(they do not depend on the inputs of the current step); ``at_limit``
(Boolean: a joint is held at a stop) and ``limit_joint`` (Integer: the first
stop reached, +j at joint j's upper limit, -j at its lower, 0 none);
``tau_applied1..3`` (N m), the torque the actuators applied over the last step
(the input held, saturated at ``tau_max``; zero before the first step). It
integrates M q'' + C q' + G + F(q') = tau with exact stick–slip friction and
hard joint stops (:mod:`irb140.sim.plant`), with internal steps of at most
4 ms whatever the communication step (``substeps`` per 4 ms).

Parameters, all unknown to the controller: initial state ``q0_1..3`` (rad),
``qd0_1..3`` (rad/s); ``friction`` (on/off), ``coulomb1..3`` (N m) and
``viscous1..3`` (N m s/rad), Appendix D by default; ``tau_max1..3`` (N m,
0 = unlimited); ``inertia_scale`` on every mass and inertia;
``mass_scale1..3`` on each link's mass and inertia; ``payload`` (kg, a point
mass at the tool point); ``joint_limits`` (hard stops on/off) at
``q_min1..3`` / ``q_max1..3`` (rad, Table 4.1 by default); ``substeps``
(classical Runge–Kutta steps per 4 ms).
"""

from __future__ import annotations

import math

from irb140_unit_support import ContractUnit, FmiError, finite, positive, values, vector

from irb140.binding import core, raise_typed
from irb140.model.parameters import COULOMB, Q_MAX, Q_MIN, SAMPLE_TIME, VISCOUS, RobotParameters
from irb140.sim import plant


class IRB140PlantUnit(ContractUnit):
    """The 3-DOF IRB140 with Coulomb and viscous friction and joint stops."""

    author = "irb140-topp"
    description = "ABB IRB140 (3 DOF): M q'' + C q' + G + F(q') = tau, stick-slip friction, joint stops"
    #: For every output, the inputs it depends on within a step (none: outputs are states).
    output_dependencies = {
        name: [] for name in vector("q") + vector("qd") + vector("tau_applied") + ["at_limit", "limit_joint"]
    }

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for i in range(1, 4):
            setattr(self, f"tau{i}", 0.0)
            setattr(self, f"q{i}", 0.0)
            setattr(self, f"qd{i}", 0.0)
            setattr(self, f"q0_{i}", 0.0)
            setattr(self, f"tau_applied{i}", 0.0)
            setattr(self, f"qd0_{i}", 0.0)
            setattr(self, f"coulomb{i}", COULOMB[i - 1])
            setattr(self, f"viscous{i}", VISCOUS[i - 1])
            setattr(self, f"tau_max{i}", 0.0)
            setattr(self, f"mass_scale{i}", 1.0)
            setattr(self, f"q_min{i}", Q_MIN[i - 1])
            setattr(self, f"q_max{i}", Q_MAX[i - 1])
        self.at_limit = False
        self.limit_joint = 0
        self.friction = True
        self.inertia_scale = 1.0
        self.payload = 0.0
        self.joint_limits = True
        self.substeps = 1
        self.declare(vector("tau"), "input", unit="N.m", description="joint torque")
        self.declare(vector("q"), "output", unit="rad", description="joint angle")
        self.declare(vector("qd"), "output", unit="rad/s", description="joint velocity")
        self.declare(
            vector("tau_applied"),
            "output",
            unit="N.m",
            description="torque applied over the last step (saturated at tau_max)",
        )
        self.declare(["at_limit"], "output", kind=bool, description="a joint is held at a stop")
        self.declare(
            ["limit_joint"],
            "output",
            kind=int,
            description="first stop reached: +j upper, -j lower limit of joint j, 0 none",
        )
        self.declare(vector("q0_", 3), "parameter", unit="rad", description="initial joint angle")
        self.declare(vector("qd0_", 3), "parameter", unit="rad/s", description="initial joint velocity")
        self.declare(["friction"], "parameter", kind=bool, description="Coulomb + viscous friction on")
        self.declare(vector("coulomb"), "parameter", unit="N.m", description="Coulomb friction")
        self.declare(vector("viscous"), "parameter", unit="N.m.s/rad", description="viscous friction")
        self.declare(vector("tau_max"), "parameter", unit="N.m", description="torque limit (0: none)")
        self.declare(["inertia_scale"], "parameter", unit="1", description="scale on every link's mass and inertia")
        self.declare(vector("mass_scale"), "parameter", unit="1", description="scale on this link's mass and inertia")
        self.declare(["payload"], "parameter", unit="kg", description="point mass at the tool point")
        self.declare(["joint_limits"], "parameter", kind=bool, description="hard stops at q_min / q_max")
        self.declare(vector("q_min"), "parameter", unit="rad", description="lower joint limit")
        self.declare(vector("q_max"), "parameter", unit="rad", description="upper joint limit")
        self.declare(["substeps"], "parameter", kind=int, description="classical Runge-Kutta steps per 4 ms")
        self.config = None
        self.state = None

    def setup(self):
        for name in ("q0_", "qd0_", "q_min", "q_max"):
            for i, v in enumerate(values(self, name)):
                finite(f"{name}{i + 1}", v)
        for name in ("coulomb", "viscous", "tau_max"):
            for i, v in enumerate(values(self, name)):
                finite(f"{name}{i + 1}", v, non_negative=True)
        for name in ("inertia_scale",) + tuple(vector("mass_scale")):
            positive(self, name, float(getattr(self, name)))
        if not (math.isfinite(float(self.payload)) and float(self.payload) >= 0.0):
            raise FmiError(f"parameter payload = {float(self.payload)!r} must be a non-negative mass in kg")
        if int(self.substeps) < 1:
            raise FmiError(f"parameter substeps = {int(self.substeps)} must be a whole number >= 1")
        for i, (lo, hi) in enumerate(zip(values(self, "q_min"), values(self, "q_max"))):
            if not lo < hi:
                raise FmiError(
                    f"parameters q_min{i + 1} = {lo!r} and q_max{i + 1} = {hi!r}: the lower limit must be below the upper"
                )
        params = RobotParameters(
            coulomb=values(self, "coulomb"),
            viscous=values(self, "viscous"),
            q_min=values(self, "q_min"),
            q_max=values(self, "q_max"),
        )
        params = params.modified(float(self.inertia_scale), values(self, "mass_scale"), float(self.payload))
        tau_max = values(self, "tau_max")
        self.config = plant.PlantConfig(
            params,
            friction=bool(self.friction),
            tau_max=tau_max if any(v > 0.0 for v in tau_max) else None,
            substeps=int(self.substeps),
            joint_limits=bool(self.joint_limits),
        )
        start = plant.initial_state(self.config, values(self, "q0_"), values(self, "qd0_"))
        # The core's state: (q, qd, modes, stops, limit_hit).
        self.state = (start.q, start.qd, start.modes, start.stops, start.limit_hit)
        self.applied = (0.0, 0.0, 0.0)
        self._configs = {}

    def compute_outputs(self):
        (self.q1, self.q2, self.q3), (self.qd1, self.qd2, self.qd3), _, stops, self.limit_joint = self.state
        self.at_limit = any(stops)
        self.tau_applied1, self.tau_applied2, self.tau_applied3 = self.applied

    def advance(self, current_time, step_size):
        # Internal steps of at most 4 ms (substeps each), whatever the communication step:
        # the accuracy the plant is tested for holds for any step size.
        n = max(1, math.ceil(step_size / SAMPLE_TIME - 1e-9))
        config = self._configs.get(n)
        if config is None:
            from dataclasses import replace

            config = self._configs[n] = replace(self.config, substeps=self.config.substeps * n).core_config
        tau = (self.tau1, self.tau2, self.tau3)
        try:
            self.state = core.plant_step(config, self.state, tau, step_size)
        except core.CoreError as err:
            raise_typed(err)
        self.applied = core.plant_saturate(config, tau)
        return True
