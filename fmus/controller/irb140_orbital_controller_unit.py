"""FMI 2.0 co-simulation unit: the orbital-stabilising controller (5.9) (thesis Fig. C.3).

Inputs ``q1..3``, ``qd1..3`` (measured, rad and rad/s) and ``q_ref1..3``,
``qd_ref1..3``, ``qdd_ref1..3`` (from the trajectory unit). Outputs
``tau1..3`` (N m)::

    tau = M^(q) (qdd* + v) + C^(q, qd) qd* + G^(q) + F^(qd*),
    v   = -wp (q - q*) - wd (qd - qd*) - wi xi [- wu v_prev]

(:func:`irb140.control.controllers.orbital_torque`). With ``timing = "gauss-seidel"``
the torque is computed from the inputs of the present communication point
(direct feedthrough, held by the plant over the step); with ``timing =
"jacobi"`` the torque is the one computed at the last step from that step's
inputs, for the next interval (a Jacobi master hands it to the plant one step
later). Parameters: ``wp1..3`` (1/s^2), ``wd1..3`` (1/s), ``wi1..3`` (1/s^3),
``wu1..3``, by default the discrete LQR design recorded at build time
(``irb140 gains``); ``timing``; ``integral_max`` (rad/s^2),
``tangential_max`` (m/s^2); ``position_filter`` (the gain L of the position
filter, 1 for none); ``friction_compensation`` (on/off); ``model_scale`` on
the model's masses and inertias (model-mismatch studies). The unit keeps the
integral ``xi``, its last command and the filter's estimate between steps.
"""

from __future__ import annotations

from operator import attrgetter

from irb140_unit_support import CONTROLLER_INPUTS, ContractUnit, controller_model, declare_controller, values, vector

from irb140.control.controllers import ControllerState, FeedbackGains, orbital_torque

#: The inputs in one read: q, qd, q_ref, qd_ref, qdd_ref (three each).
_INPUTS = attrgetter(*CONTROLLER_INPUTS)

GAINS = {
    "wp": ("1/s2", "position gain Lp (times M^(q): N m/rad)"),
    "wd": ("1/s", "velocity gain Ld (times M^(q): N m s/rad)"),
    "wi": ("1/s3", "integral gain Li (times M^(q): N m/(rad s))"),
    "wu": ("1", "gain on the previous feedback command (Jacobi timing)"),
}


class IRB140OrbitalControllerUnit(ContractUnit):
    """Orbital stabilisation with model-based feed-forward, inertia-shaped feedback and friction compensation."""

    author = "irb140-topp"
    description = "IRB140 orbital-stabilising controller, thesis eq. (5.9)"
    output_dependencies = {f"tau{i}": CONTROLLER_INPUTS for i in (1, 2, 3)}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        defaults = self.build.get("controller_defaults", {})
        declare_controller(self, friction_compensation=True)
        for name, (unit, description) in GAINS.items():
            for i in (1, 2, 3):
                setattr(self, f"{name}{i}", float(defaults.get(f"{name}{i}", 0.0)))
            self.declare(vector(name), "parameter", unit=unit, description=description)
        self.timing = str(defaults.get("timing", "gauss-seidel"))
        self.integral_max = float(defaults.get("integral_max", 200.0))
        self.tangential_max = float(defaults.get("tangential_max", 100.0))
        self.position_filter = float(defaults.get("position_filter", 1.0))
        self.declare(["timing"], "parameter", kind=str, description="master timing of the gains: gauss-seidel | jacobi")
        self.declare(["integral_max"], "parameter", unit="rad/s2", description="bound on the integral's acceleration")
        self.declare(["tangential_max"], "parameter", unit="m/s2",
                     description="bound on the feedback's tool acceleration along the path (0: none)")
        self.declare(["position_filter"], "parameter", unit="1", description="gain of the position filter in (0, 1]; 1: none")
        self.model = None
        self.gains = None
        self.memory = ControllerState()
        self.pending = None
        self.command = (0.0, 0.0, 0.0)
        self.step_size = self.default_experiment.step_size

    def setup(self):
        self.model = controller_model(self)
        try:
            self.gains = FeedbackGains(values(self, "wp"), values(self, "wd"), values(self, "wi"), values(self, "wu"),
                                       self.timing, float(self.integral_max), float(self.tangential_max),
                                       float(self.position_filter))
        except Exception as err:
            raise type(err)(f"parameters: {err}") from None
        self.memory = ControllerState()
        self.command = None

    def _law(self):
        v = _INPUTS(self)  # floats: the contract converts what it sets
        return orbital_torque(
            self.model, self.gains, self.memory, v[0:3], v[3:6], v[6:9], v[9:12], v[12:15], self.step_size,
            bool(self.friction_compensation),
        )

    def compute_outputs(self):
        if self.gains.timing == "jacobi" and self.command is not None:
            self.tau1, self.tau2, self.tau3 = self.command  # computed at the last step, for this interval
            return
        # Gauss-Seidel, or Jacobi before the first step: the torque of the present inputs (under
        # Jacobi, the first interval's, recomputed as long as the initial inputs change).
        tau, self.pending = self._law()
        self.tau1, self.tau2, self.tau3 = tau

    def advance(self, current_time, step_size):
        if self.gains.timing == "jacobi":
            self.command, self.memory = self._law()  # acts over the next interval
        else:
            self.memory = self.pending  # the outputs of this point are fresh (computed before the step)
        self.step_size = step_size  # the time between samples, for the integral and the filter
        return True
