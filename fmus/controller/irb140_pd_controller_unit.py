"""FMI 2.0 co-simulation unit: PD control with gravity compensation (thesis Section 2.4).

The same connectors as the orbital controller, so that one replaces the
other by changing only the FMU in the system description (``qdd_ref1..3``
are accepted and unused):

    tau = G^(q) + Kp (q* - q) + Kd (qd* - qd) [+ F^(qd*)]      ((2.32), erratum 5)

Parameters: ``kp1..3`` (N m/rad) and ``kd1..3`` (N m s/rad), by default the
thesis's validation gains Kp = 150, Kd = 50 (Section 3.3);
``friction_compensation`` (off by default); ``model_scale``.
"""

from __future__ import annotations

from irb140_unit_support import FastRealAccess, check_library, guarded_init, guarded_step, controller_setup, register, values, vector
from pythonfmu import Fmi2Slave

from irb140.controllers import pd_gravity_torque

INPUTS = vector("q") + vector("qd") + vector("q_ref") + vector("qd_ref") + vector("qdd_ref")

#: Section 3.3: Kp = diag(150), Kd = diag(50).
THESIS_KP, THESIS_KD = 150.0, 50.0


class IRB140PDControllerUnit(FastRealAccess, Fmi2Slave):
    """PD with gravity compensation."""

    author = "irb140-topp"
    description = "IRB140 PD controller with gravity compensation, thesis Section 2.4"
    output_dependencies = {name: vector("q") + vector("qd") + vector("q_ref") + vector("qd_ref") for name in vector("tau")}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.build = check_library(self.resources)
        for name in INPUTS:
            setattr(self, name, 0.0)
        for i in range(1, 4):
            setattr(self, f"tau{i}", 0.0)
            setattr(self, f"kp{i}", THESIS_KP)
            setattr(self, f"kd{i}", THESIS_KD)
        self.friction_compensation = False
        self.model_scale = 1.0
        register(self, vector("q"), "input", description="measured joint angle, rad")
        register(self, vector("qd"), "input", description="measured joint velocity, rad/s")
        register(self, vector("q_ref"), "input", description="reference joint angle, rad")
        register(self, vector("qd_ref"), "input", description="reference joint velocity, rad/s")
        register(self, vector("qdd_ref"), "input", description="reference acceleration (unused), rad/s^2")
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
        self.tau1, self.tau2, self.tau3 = pd_gravity_torque(
            self.model, self.gains, values(self, "q"), values(self, "qd"), values(self, "q_ref"), values(self, "qd_ref"), bool(self.friction_compensation)
        )

    @guarded_step
    def do_step(self, current_time, step_size):
        self._update()
        return True
