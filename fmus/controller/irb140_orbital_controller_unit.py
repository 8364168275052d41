"""FMI 2.0 co-simulation unit: the orbital-stabilising controller (5.9) (thesis Fig. C.3).

Inputs ``q1..3``, ``qd1..3`` (measured, rad and rad/s) and ``q_ref1..3``,
``qd_ref1..3``, ``qdd_ref1..3`` (from the trajectory unit). Outputs
``tau1..3`` (N m), computed from the inputs of the current step and held by
the plant over the step (a 4 ms digital controller)::

    tau = M^(q) (qdd* + v) + C^(q, qd) qd* + G^(q) + F^(qd*),
    v   = -wp (q - q*) - wd (qd - qd*) - wi xi [- wu v_prev]

(:func:`irb140.controllers.orbital_torque`). Parameters: ``wp1..3`` (1/s^2),
``wd1..3`` (1/s), ``wi1..3`` (1/s^3), ``wu1..3`` (Jacobi timing), by default
the discrete LQR design recorded at build time (``irb140 gains``);
``timing`` (``gauss-seidel`` or ``jacobi``: the master timing the gains are
for); ``integral_max`` (rad/s^2), ``tangential_max`` (m/s^2);
``position_filter`` (the gain L of the position filter, 1 for none);
``friction_compensation`` (on/off); ``model_scale`` on the model's masses
and inertias (model-mismatch studies). The unit keeps the integral ``xi``
and its last command between steps.
"""

from __future__ import annotations

from irb140_unit_support import (
    CONTROLLER_INPUTS,
    FastRealAccess,
    check_library,
    controller_model,
    guarded_init,
    guarded_step,
    register,
    register_controller,
    values,
    vector,
)
from pythonfmu import Fmi2Slave

from irb140.controllers import ControllerState, FeedbackGains, orbital_torque
from irb140.errors import IRB140Error

GAIN_NAMES = {
    "wp": "position gain Lp, 1/s^2 (times M^(q): N m/rad)",
    "wd": "velocity gain Ld, 1/s (times M^(q): N m s/rad)",
    "wi": "integral gain Li, 1/s^3 (times M^(q): N m/(rad s))",
    "wu": "gain on the previous feedback command (Jacobi timing), 1",
}


class IRB140OrbitalControllerUnit(FastRealAccess, Fmi2Slave):
    """Orbital stabilisation with model-based feed-forward, inertia-shaped feedback and friction compensation."""

    author = "irb140-topp"
    description = "IRB140 orbital-stabilising controller, thesis eq. (5.9)"
    output_dependencies = {f"tau{i}": CONTROLLER_INPUTS for i in (1, 2, 3)}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.build = check_library(self.resources)
        defaults = self.build.get("controller_defaults", {})
        register_controller(self, friction_compensation=True)
        for name, description in GAIN_NAMES.items():
            for i in (1, 2, 3):
                setattr(self, f"{name}{i}", float(defaults.get(f"{name}{i}", 0.0)))
            register(self, vector(name), "parameter", description=description)
        self.timing = str(defaults.get("timing", "gauss-seidel"))
        self.integral_max = float(defaults.get("integral_max", 200.0))
        self.tangential_max = float(defaults.get("tangential_max", 100.0))
        self.position_filter = float(defaults.get("position_filter", 1.0))
        register(self, ["timing"], "parameter", kind=str, description="master timing of the gains: gauss-seidel | jacobi")
        register(self, ["integral_max"], "parameter", description="bound on the integral's acceleration, rad/s^2")
        register(self, ["tangential_max"], "parameter", description="bound on the feedback's tool acceleration along the path, m/s^2 (0: none)")
        register(self, ["position_filter"], "parameter", description="gain of the position filter in (0, 1]; 1: none")
        self.model = None
        self.gains = None
        self.memory = ControllerState()
        self.next_memory = self.memory

    @guarded_init
    def exit_initialization_mode(self):
        self.model = controller_model(self)
        try:
            self.gains = FeedbackGains(values(self, "wp"), values(self, "wd"), values(self, "wi"), values(self, "wu"),
                                       self.timing, float(self.integral_max), float(self.tangential_max),
                                       float(self.position_filter))
        except IRB140Error as err:
            raise IRB140Error(f"parameters: {err}") from None
        self._update()

    def _update(self):
        tau, self.next_memory = orbital_torque(
            self.model, self.gains, self.memory, values(self, "q"), values(self, "qd"), values(self, "q_ref"),
            values(self, "qd_ref"), values(self, "qdd_ref"), self._dt, bool(self.friction_compensation),
        )
        self.tau1, self.tau2, self.tau3 = tau

    _dt = 0.004

    @guarded_step
    def do_step(self, current_time, step_size):
        self._dt = step_size
        self._update()
        self.memory = self.next_memory
        return True
