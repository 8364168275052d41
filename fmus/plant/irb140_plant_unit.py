"""FMI 2.0 co-simulation unit: the IRB140 arm (thesis Appendix C, the S-function block).

Inputs ``tau1..3`` (N m), held over each communication step. Outputs
``q1..3`` (rad), ``qd1..3`` (rad/s): the state at the end of the last step
(they do not depend on the inputs of the current step); ``at_limit``
(Boolean: a joint is held at a stop) and ``limit_joint`` (Integer: the first
stop reached, +j at joint j's upper limit, -j at its lower, 0 none). It
integrates M q'' + C q' + G + F(q') = tau with exact stick–slip friction and
hard joint stops (:mod:`irb140.plant`).

Parameters, all unknown to the controller: initial state ``q0_1..3`` (rad),
``qd0_1..3`` (rad/s); ``friction`` (on/off), ``coulomb1..3`` (N m) and
``viscous1..3`` (N m s/rad), Appendix D by default; ``tau_max1..3`` (N m,
0 = unlimited); ``inertia_scale`` on every mass and inertia;
``mass_scale1..3`` on each link's mass and inertia; ``payload`` (kg, a point
mass at the tool point); ``joint_limits`` (hard stops on/off) at
``q_min1..3`` / ``q_max1..3`` (rad, Table 4.1 by default); ``substeps``
(Dormand–Prince steps per communication step).
"""

from __future__ import annotations

import math

from irb140_unit_support import FastRealAccess, check_library, guarded_init, guarded_step, register, values, vector
from pythonfmu import Fmi2Slave

from irb140 import plant
from irb140.errors import IRB140Error
from irb140.parameters import COULOMB, Q_MAX, Q_MIN, VISCOUS, RobotParameters


class IRB140PlantUnit(FastRealAccess, Fmi2Slave):
    """The 3-DOF IRB140 with Coulomb and viscous friction and joint stops."""

    author = "irb140-topp"
    description = "ABB IRB140 (3 DOF): M q'' + C q' + G + F(q') = tau, stick-slip friction, joint stops"
    #: For every output, the inputs it depends on within a step (none: outputs are states).
    output_dependencies = {name: [] for name in vector("q") + vector("qd") + ["at_limit", "limit_joint"]}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.build = check_library(self.resources)
        for i in range(1, 4):
            setattr(self, f"tau{i}", 0.0)
            setattr(self, f"q{i}", 0.0)
            setattr(self, f"qd{i}", 0.0)
            setattr(self, f"q0_{i}", 0.0)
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
        register(self, vector("tau"), "input", description="joint torque, N m")
        register(self, vector("q"), "output", description="joint angle, rad")
        register(self, vector("qd"), "output", description="joint velocity, rad/s")
        register(self, ["at_limit"], "output", kind=bool, description="a joint is held at a stop")
        register(self, ["limit_joint"], "output", kind=int,
                 description="first stop reached: +j upper, -j lower limit of joint j, 0 none")
        register(self, vector("q0_", 3), "parameter", description="initial joint angle, rad")
        register(self, vector("qd0_", 3), "parameter", description="initial joint velocity, rad/s")
        register(self, ["friction"], "parameter", kind=bool, description="Coulomb + viscous friction on")
        register(self, vector("coulomb"), "parameter", description="Coulomb friction, N m")
        register(self, vector("viscous"), "parameter", description="viscous friction, N m s/rad")
        register(self, vector("tau_max"), "parameter", description="torque limit, N m (0: none)")
        register(self, ["inertia_scale"], "parameter", description="scale on every link's mass and inertia")
        register(self, vector("mass_scale"), "parameter", description="scale on this link's mass and inertia")
        register(self, ["payload"], "parameter", description="point mass at the tool point, kg")
        register(self, ["joint_limits"], "parameter", kind=bool, description="hard stops at q_min / q_max")
        register(self, vector("q_min"), "parameter", description="lower joint limit, rad")
        register(self, vector("q_max"), "parameter", description="upper joint limit, rad")
        register(self, ["substeps"], "parameter", kind=int, description="Dormand-Prince sub-steps per step")
        self.config = None
        self.state = None

    @guarded_init
    def exit_initialization_mode(self):
        for name in ("q0_", "qd0_", "coulomb", "viscous", "tau_max", "q_min", "q_max"):
            for i, v in enumerate(values(self, name)):
                if not math.isfinite(v):
                    raise IRB140Error(f"parameter {name}{i + 1} = {v!r} must be a finite number")
                if name in ("coulomb", "viscous", "tau_max") and v < 0.0:
                    raise IRB140Error(f"parameter {name}{i + 1} = {v!r} must be non-negative")
        for name in ("inertia_scale",) + tuple(vector("mass_scale")):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0.0):
                raise IRB140Error(f"parameter {name} = {v!r} must be a positive number")
        payload = float(self.payload)
        if not (math.isfinite(payload) and payload >= 0.0):
            raise IRB140Error(f"parameter payload = {payload!r} must be a non-negative mass in kg")
        try:
            params = RobotParameters(coulomb=values(self, "coulomb"), viscous=values(self, "viscous"),
                                     q_min=values(self, "q_min"), q_max=values(self, "q_max"))
        except IRB140Error as err:
            raise IRB140Error(f"parameters: {err}") from None
        params = params.scaled(float(self.inertia_scale)).link_scaled(values(self, "mass_scale")).with_payload(payload)
        tau_max = values(self, "tau_max")
        self.config = plant.PlantConfig(
            params,
            friction=bool(self.friction),
            tau_max=tau_max if any(v > 0.0 for v in tau_max) else None,
            substeps=int(self.substeps),
            joint_limits=bool(self.joint_limits),
        )
        self.state = plant.initial_state(self.config, values(self, "q0_"), values(self, "qd0_"))
        self._publish()

    def _publish(self):
        (self.q1, self.q2, self.q3), (self.qd1, self.qd2, self.qd3) = self.state.q, self.state.qd
        self.at_limit = any(self.state.stops)
        self.limit_joint = self.state.limit_hit

    @guarded_step
    def do_step(self, current_time, step_size):
        self.state = plant.step(self.config, self.state, (self.tau1, self.tau2, self.tau3), step_size)
        self._publish()
        return True
