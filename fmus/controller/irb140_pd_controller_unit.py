"""FMI 2.0 co-simulation unit: PD control with gravity compensation (thesis Section 2.4).

The same connectors as the orbital controller, so that one replaces the
other by changing only the FMU in the system description (``qdd_ref1..3`` and
the feed-forward reference ``q_ff1..3``, ``qd_ff1..3``, ``qdd_ff1..3`` are
accepted and unused):

    tau = G^(q) + Kp (q* - q) + Kd (qd* - qd) [+ F^(qd*)]      ((2.32), erratum 5)

computed from the inputs of the present communication point (with ``timing = 1``,
Jacobi, from those of the last step, held until the next). Parameters:
``kp1..3`` (N m/rad) and ``kd1..3`` (N m s/rad), by default the thesis's
validation gains Kp = 150, Kd = 50 (Section 3.3); ``friction_compensation``
(off by default); ``model_scale``.
"""

from __future__ import annotations

from irb140_unit_support import (
    CONTROLLER_INPUTS,
    ContractUnit,
    controller_model,
    declare_controller,
    declare_feedforward,
    diagonal_gains,
    values,
    vector,
)

from irb140.control.controllers import pd_gravity_torque

#: Section 3.3: Kp = diag(150), Kd = diag(50).
THESIS_KP, THESIS_KD = 150.0, 50.0


class IRB140PDControllerUnit(ContractUnit):
    """PD with gravity compensation."""

    author = "irb140-topp"
    description = "IRB140 PD controller with gravity compensation, thesis Section 2.4"
    output_dependencies = {f"tau{i}": CONTROLLER_INPUTS[:12] for i in (1, 2, 3)}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        declare_controller(self, friction_compensation=False, qdd_note=" (unused)")
        declare_feedforward(self, note=" (unused)")
        for i in (1, 2, 3):
            setattr(self, f"kp{i}", THESIS_KP)
            setattr(self, f"kd{i}", THESIS_KD)
        self.declare(vector("kp"), "parameter", unit="N.m/rad", description="position gain")
        self.declare(vector("kd"), "parameter", unit="N.m.s/rad", description="velocity gain")
        self.declare_timing()
        self.model = None
        self.gains = None

    def setup(self):
        self.check_timing()
        self.model = controller_model(self)
        self.gains = diagonal_gains(self)

    def compute_outputs(self):
        self.tau1, self.tau2, self.tau3 = pd_gravity_torque(
            self.model,
            self.gains,
            values(self, "q"),
            values(self, "qd"),
            values(self, "q_ref"),
            values(self, "qd_ref"),
            bool(self.friction_compensation),
        )
