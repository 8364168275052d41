"""FMI 2.0 co-simulation unit: the orbital-stabilising controller (5.9) (thesis Fig. C.3).

Inputs ``q1..3``, ``qd1..3`` (measured, rad and rad/s) and ``q_ref1..3``,
``qd_ref1..3``, ``qdd_ref1..3`` (from the trajectory unit). Outputs
``tau1..3`` (N m)::

    tau = M^(q^) (qdd*^ + v) + C^(q^, qd^) qd*^ + G^(q^) + F^(qd*^),
    v   = -wp y^ - wd y^' - wi xi^

with the feed-forward reference ``q_ff1..3``, ``qd_ff1..3``, ``qdd_ff1..3`` (where
the torque acts, from the trajectory unit) as ``q*^``, ``qd*^``, ``qdd*^``

(:func:`irb140.control.controllers.orbital_torque`): the error predicted where the
torque acts, from the measured one and the commands in flight. The loop's delay is
declared by two Integer parameters: ``timing`` (0 Gauss–Seidel: the torque of the
present inputs acts over the present step, the outputs depend on the inputs; 1
Jacobi: the torque is computed at the step from that step's inputs and shown for
the next interval, as a Jacobi master hands it to the plant one step later) and
``delay_steps`` (whole samples by which the measurement is older than the
communication point, e.g. a sensor's delay). Parameters: ``wp1..3`` (1/s^2),
``wd1..3`` (1/s), ``wi1..3`` (1/s^3), by default the discrete LQR design recorded
at build time (``irb140 gains``); ``integral_max`` (rad/s^2), ``tangential_max``
(m/s^2); ``position_filter`` (the gain L of the position filter, 1 for none);
``tau_max1..3`` (N m, the actuators' limits the command is saturated at, with
anti-windup on the integral; 0 none); ``friction_compensation`` (on/off);
``model_scale`` on the model's masses and inertias (model-mismatch studies). The
unit keeps the integral, the commands in flight and the filter's estimate between
steps.
"""

from __future__ import annotations

from operator import attrgetter

from irb140_unit_support import (
    CONTROLLER_INPUTS,
    FEEDFORWARD_INPUTS,
    ContractUnit,
    FmiError,
    controller_model,
    declare_controller,
    declare_feedforward,
    values,
    vector,
)

from irb140.binding import core
from irb140.control.controllers import MAX_DELAY_STEPS, TIMINGS, ControllerState, FeedbackGains, law_config

#: The inputs in one read: q, qd, q_ref, qd_ref, qdd_ref, q_ff, qd_ff, qdd_ff (three each).
_INPUTS = attrgetter(*CONTROLLER_INPUTS, *FEEDFORWARD_INPUTS)

GAINS = {
    "wp": ("1/s2", "position gain Lp (times M^(q): N m/rad)"),
    "wd": ("1/s", "velocity gain Ld (times M^(q): N m s/rad)"),
    "wi": ("1/s3", "integral gain Li (times M^(q): N m/(rad s))"),
}


class IRB140OrbitalControllerUnit(ContractUnit):
    """Orbital stabilisation with model-based feed-forward, inertia-shaped feedback and friction compensation."""

    author = "irb140-topp"
    description = "IRB140 orbital-stabilising controller, thesis eq. (5.9)"
    output_dependencies = {
        name: CONTROLLER_INPUTS + FEEDFORWARD_INPUTS for name in vector("tau") + ["payload_estimate"]
    }

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        defaults = self.build.get("controller_defaults", {})
        declare_controller(self, friction_compensation=True)
        declare_feedforward(self)
        for name, (unit, description) in GAINS.items():
            for i in (1, 2, 3):
                setattr(self, f"{name}{i}", float(defaults.get(f"{name}{i}", 0.0)))
            self.declare(vector(name), "parameter", unit=unit, description=description)
        self.timing = int(defaults.get("timing", 0))
        self.delay_steps = int(defaults.get("delay_steps", 0))
        self.integral_max = float(defaults.get("integral_max", 200.0))
        self.tangential_max = float(defaults.get("tangential_max", 100.0))
        self.position_filter = float(defaults.get("position_filter", 1.0))
        for i in (1, 2, 3):
            setattr(self, f"tau_max{i}", 0.0)
        self.declare(
            ["timing"],
            "parameter",
            kind=int,
            description="master timing: 0 Gauss-Seidel (the torque acts at once), 1 Jacobi (one step later)",
        )
        self.declare(
            ["delay_steps"],
            "parameter",
            kind=int,
            description=f"samples by which the measurement is late (0-{MAX_DELAY_STEPS})",
        )
        self.declare(["integral_max"], "parameter", unit="rad/s2", description="bound on the integral's acceleration")
        self.declare(
            ["tangential_max"],
            "parameter",
            unit="m/s2",
            description="bound on the feedback's tool acceleration along the path (0: none)",
        )
        self.declare(
            ["position_filter"], "parameter", unit="1", description="gain of the position filter in (0, 1]; 1: none"
        )
        self.declare(
            vector("tau_max"),
            "parameter",
            unit="N.m",
            description="actuator limit the command is saturated at (0: none)",
        )
        self.payload = 0.0
        self.payload_window = 0.1
        self.payload_estimate = 0.0
        self.declare(["payload"], "parameter", unit="kg", description="payload the model starts with")
        self.declare(
            ["payload_window"],
            "parameter",
            unit="s",
            description="averaging time of the payload fit (0: no fit, the payload as given)",
        )
        self.declare(["payload_estimate"], "output", unit="kg", description="the payload the model carries")
        self.model = None
        self.gains = None
        self.law = None  # the core's configuration of the law (made at setup)
        self.memory = ControllerState().packed  # the law's memory, as the core keeps it
        self.pending = None
        self.command = (0.0, 0.0, 0.0)
        self.step_size = self.default_experiment.step_size

    def setup(self):
        self.model = controller_model(self)
        timing = int(self.timing)
        if timing not in (0, 1):
            raise FmiError(f"parameter timing = {timing}: must be 0 (Gauss-Seidel) or 1 (Jacobi)")
        try:
            self.gains = FeedbackGains(
                values(self, "wp"),
                values(self, "wd"),
                values(self, "wi"),
                TIMINGS[timing],
                int(self.delay_steps),
                float(self.integral_max),
                float(self.tangential_max),
                float(self.position_filter),
                values(self, "tau_max"),
                float(self.payload),
                float(self.payload_window),
            )
        except Exception as err:
            raise type(err)(f"parameters: {err}") from None
        self.law = law_config(self.model, self.gains, bool(self.friction_compensation))
        self.memory = ControllerState().packed
        self.command = None

    def _law(self):
        """The core's law at the present inputs: ``(tau, payload, memory)``."""
        v = _INPUTS(self)  # floats: the contract converts what it sets
        return core.orbital_torque(
            self.law, self.memory, v[0:3], v[3:6], v[6:9], v[9:12], v[12:15], v[15:24], self.step_size
        )

    def compute_outputs(self):
        if self.command is not None and (self.gains.timing == "jacobi" or self.input_age > 0.0):
            # Jacobi: the torque computed at the last step, for this interval. Gauss-Seidel read
            # after a step with no new inputs (a Jacobi master): the torque of those inputs.
            (self.tau1, self.tau2, self.tau3), self.payload_estimate = self.command
            return
        # Gauss-Seidel, or Jacobi before the first step: the torque of the present inputs (under
        # Jacobi, the first interval's, recomputed as long as the initial inputs change).
        (self.tau1, self.tau2, self.tau3), self.payload_estimate, self.pending = self._law()

    def advance(self, current_time, step_size):
        if self.gains.timing == "jacobi":
            tau, payload, self.memory = self._law()  # acts over the next interval
        else:  # computed before the step
            tau, payload, self.memory = (self.tau1, self.tau2, self.tau3), self.payload_estimate, self.pending
        self.command = (tau, payload)
        self.step_size = step_size  # the time between samples, for the integral and the filter
        return True
