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

from irb140_unit_support import (
    CONTROLLER_INPUTS,
    FastRealAccess,
    check_library,
    controller_setup,
    guarded_init,
    guarded_step,
    register_controller,
    values,
)
from pythonfmu import Fmi2Slave

from irb140.controllers import orbital_torque



class IRB140OrbitalControllerUnit(FastRealAccess, Fmi2Slave):
    """Orbital stabilisation with model-based feed-forward and friction compensation."""

    author = "irb140-topp"
    description = "IRB140 orbital-stabilising controller, thesis eq. (5.9)"
    output_dependencies = {f"tau{i}": CONTROLLER_INPUTS for i in (1, 2, 3)}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.build = check_library(self.resources)
        defaults = self.build.get("controller_defaults", {})
        register_controller(self, [defaults.get(f"kp{i}", 0.0) for i in (1, 2, 3)], [defaults.get(f"kd{i}", 0.0) for i in (1, 2, 3)], friction_compensation=True)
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
