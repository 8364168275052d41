"""FMI 2.0 co-simulation unit: joint encoders between the plant and the controller.

Inputs ``q1..3`` (rad), ``qd1..3`` (rad/s): the plant's true state. Outputs
``q_meas1..3`` (rad), ``qd_meas1..3`` (rad/s): what the controller and the
trajectory unit see, computed from the inputs of the present communication
point (:class:`irb140.sim.sensor.Sensor`; reading them twice gives the same
sample, the noise is drawn once per step). Read after a step, before new inputs
(as a Jacobi master reads), they hold the measurement of the point just ended:
a Jacobi master thus adds one sample to the sensor's ``delay_steps``.

Parameters: ``resolution`` (encoder quantisation, rad; 0 none), ``noise_q``
(rad) and ``noise_qd`` (rad/s), standard deviations of Gaussian noise;
``seed`` (Integer); ``differenced`` (Boolean: the velocity differenced from the
measured positions instead of measured); ``delay_steps`` (Integer, whole steps
of delay); ``timing`` (Integer: 1 Jacobi, the sample of each step is shown until
the next step).
"""

from __future__ import annotations

from irb140_unit_support import ContractUnit, values, vector

from irb140.sim.sensor import Sensor, SensorConfig

OUTPUTS = vector("q_meas") + vector("qd_meas")


class IRB140SensorUnit(ContractUnit):
    """Encoder quantisation, Gaussian noise, differenced velocity and delay."""

    author = "irb140-topp"
    description = "IRB140 joint sensors: quantisation, noise, velocity by differencing, delay"
    output_dependencies = {name: vector("q") + vector("qd") for name in OUTPUTS}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in vector("q") + vector("qd") + OUTPUTS:
            setattr(self, name, 0.0)
        self.resolution = 0.0
        self.noise_q = 0.0
        self.noise_qd = 0.0
        self.seed = 0
        self.differenced = False
        self.delay_steps = 0
        self.declare(vector("q"), "input", unit="rad", description="true joint angle")
        self.declare(vector("qd"), "input", unit="rad/s", description="true joint velocity")
        self.declare(vector("q_meas"), "output", unit="rad", description="measured joint angle")
        self.declare(vector("qd_meas"), "output", unit="rad/s", description="measured joint velocity")
        self.declare(["resolution"], "parameter", unit="rad", description="encoder quantisation step (0: none)")
        self.declare(["noise_q"], "parameter", unit="rad", description="position noise standard deviation")
        self.declare(["noise_qd"], "parameter", unit="rad/s", description="velocity noise standard deviation")
        self.declare(["seed"], "parameter", kind=int, description="seed of the noise generator")
        self.declare(
            ["differenced"],
            "parameter",
            kind=bool,
            description="velocity differenced from the measured positions (false: measured)",
        )
        self.declare(["delay_steps"], "parameter", kind=int, description="delay in whole steps")
        self.declare_timing()
        self.sensor = None

    def setup(self):
        self.check_timing()
        config = SensorConfig(
            float(self.resolution),
            float(self.noise_q),
            float(self.noise_qd),
            int(self.seed),
            "differenced" if self.differenced else "measured",
            int(self.delay_steps),
        )
        self.sensor = Sensor(config, self.default_experiment.step_size)

    def compute_outputs(self):
        if self.input_age > 0.0 and self.sensor.last is not None:
            # Read after a step with no new inputs (a Jacobi master): the inputs are those of the
            # point just ended, whose measurement stands until the next point's inputs arrive.
            measurement = self.sensor.last
        else:
            measurement = self.sensor.sample(values(self, "q"), values(self, "qd"))
        (self.q_meas1, self.q_meas2, self.q_meas3), (self.qd_meas1, self.qd_meas2, self.qd_meas3) = measurement

    def advance(self, current_time, step_size):
        self.sensor.dt = step_size
        self.sensor.commit(values(self, "q"), values(self, "qd"))
        return True
