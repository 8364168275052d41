"""FMI 2.0 co-simulation unit: the orbital-stabilising controller (5.9) (thesis Fig. C.3).

Inputs ``q1..3``, ``qd1..3`` (measured, rad and rad/s) and ``q_ref1..3``,
``qd_ref1..3``, ``qdd_ref1..3`` (from the trajectory unit). Outputs
``tau1..3`` (N m), computed from the inputs of the current step and held by
the plant over the step (a 4 ms digital controller):

    tau = M^(q) qdd* + C^(q, qd) qd* + G^(q) + F^(qd*) - Kp (q - q*) - Kd (qd - qd*).

Parameters: ``kp1..3`` (N m/rad), ``kd1..3`` (N m s/rad), by default the
discrete LQR design recorded at build time (``irb140 gains``);
``friction_compensation`` (on/off); ``model_scale`` on the model's masses and
inertias (model-mismatch studies).
"""

from __future__ import annotations

from irb140_unit_support import FastRealAccess, check_library, guarded_init, guarded_step, controller_setup, register, values, vector
from pythonfmu import Fmi2Slave

from irb140.controllers import orbital_torque

INPUTS = vector("q") + vector("qd") + vector("q_ref") + vector("qd_ref") + vector("qdd_ref")


class IRB140OrbitalControllerUnit(FastRealAccess, Fmi2Slave):
    """Orbital stabilisation with model-based feed-forward and friction compensation."""

    author = "irb140-topp"
    description = "IRB140 orbital-stabilising controller, thesis eq. (5.9)"
    output_dependencies = {name: INPUTS for name in vector("tau")}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.build = check_library(self.resources)
        defaults = self.build.get("controller_defaults", {})
        for name in INPUTS:
            setattr(self, name, 0.0)
        for i in range(1, 4):
            setattr(self, f"tau{i}", 0.0)
            setattr(self, f"kp{i}", float(defaults.get(f"kp{i}", 0.0)))
            setattr(self, f"kd{i}", float(defaults.get(f"kd{i}", 0.0)))
        self.friction_compensation = True
        self.model_scale = 1.0
        register(self, vector("q"), "input", description="measured joint angle, rad")
        register(self, vector("qd"), "input", description="measured joint velocity, rad/s")
        register(self, vector("q_ref"), "input", description="reference Phi(s), rad")
        register(self, vector("qd_ref"), "input", description="reference Phi'(s) sd, rad/s")
        register(self, vector("qdd_ref"), "input", description="reference acceleration, rad/s^2")
        register(self, vector("tau"), "output", description="joint torque, N m")
        register(self, vector("kp"), "parameter", description="position gain, N m/rad")
        register(self, vector("kd"), "parameter", description="velocity gain, N m s/rad")
        register(self, ["friction_compensation"], "parameter", kind=bool, description="add F^(qd*)")
        register(self, ["model_scale"], "parameter", description="scale on the model's masses and inertias")
        self.model = None
        self.gains = None

    @guarded_init
    def exit_initialization_mode(self):
        self.gains, self.model = controller_setup(self)
        self._update()

    def _update(self):
        self.tau1, self.tau2, self.tau3 = orbital_torque(
            self.model, self.gains, values(self, "q"), values(self, "qd"), values(self, "q_ref"), values(self, "qd_ref"), values(self, "qdd_ref"),
            bool(self.friction_compensation),
        )

    @guarded_step
    def do_step(self, current_time, step_size):
        self._update()
        return True
