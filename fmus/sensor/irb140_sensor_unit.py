"""FMI 2.0 co-simulation unit: joint encoders between the plant and the controller.

Inputs ``q1..3`` (rad), ``qd1..3`` (rad/s): the plant's true state. Outputs
``q_meas1..3`` (rad), ``qd_meas1..3`` (rad/s): what the controller and the
trajectory unit see, computed from the inputs of the current step
(:class:`irb140.sensor.Sensor`).

Parameters: ``resolution`` (encoder quantisation, rad; 0 none), ``noise_q``
(rad) and ``noise_qd`` (rad/s), standard deviations of Gaussian noise;
``seed`` (Integer); ``velocity`` (``measured`` or ``differenced`` from the
measured positions); ``delay_steps`` (Integer, whole steps of delay).
"""

from __future__ import annotations

from irb140_unit_support import FastRealAccess, check_library, guarded_init, guarded_step, register, values, vector
from pythonfmu import Fmi2Slave

from irb140.errors import IRB140Error
from irb140.sensor import Sensor, SensorConfig

OUTPUTS = vector("q_meas") + vector("qd_meas")


class IRB140SensorUnit(FastRealAccess, Fmi2Slave):
    """Encoder quantisation, Gaussian noise, differenced velocity and delay."""

    author = "irb140-topp"
    description = "IRB140 joint sensors: quantisation, noise, velocity by differencing, delay"
    output_dependencies = {name: vector("q") + vector("qd") for name in OUTPUTS}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.build = check_library(self.resources)
        for name in vector("q") + vector("qd") + OUTPUTS:
            setattr(self, name, 0.0)
        self.resolution = 0.0
        self.noise_q = 0.0
        self.noise_qd = 0.0
        self.seed = 0
        self.velocity = "measured"
        self.delay_steps = 0
        register(self, vector("q"), "input", description="true joint angle, rad")
        register(self, vector("qd"), "input", description="true joint velocity, rad/s")
        register(self, vector("q_meas"), "output", description="measured joint angle, rad")
        register(self, vector("qd_meas"), "output", description="measured joint velocity, rad/s")
        register(self, ["resolution"], "parameter", description="encoder quantisation step, rad (0: none)")
        register(self, ["noise_q"], "parameter", description="position noise standard deviation, rad")
        register(self, ["noise_qd"], "parameter", description="velocity noise standard deviation, rad/s")
        register(self, ["seed"], "parameter", kind=int, description="seed of the noise generator")
        register(self, ["velocity"], "parameter", kind=str, description="measured | differenced")
        register(self, ["delay_steps"], "parameter", kind=int, description="delay in whole steps")
        self.sensor = None

    @guarded_init
    def exit_initialization_mode(self):
        try:
            config = SensorConfig(float(self.resolution), float(self.noise_q), float(self.noise_qd), int(self.seed),
                                  str(self.velocity), int(self.delay_steps))
        except IRB140Error as err:
            raise IRB140Error(f"parameters: {err}") from None
        self.sensor = Sensor(config, 0.004)
        self._publish(self.sensor.peek(values(self, "q"), values(self, "qd")))

    def _publish(self, measurement):
        (self.q_meas1, self.q_meas2, self.q_meas3), (self.qd_meas1, self.qd_meas2, self.qd_meas3) = measurement

    @guarded_step
    def do_step(self, current_time, step_size):
        self.sensor.dt = step_size
        self._publish(self.sensor.measure(values(self, "q"), values(self, "qd")))
        return True
