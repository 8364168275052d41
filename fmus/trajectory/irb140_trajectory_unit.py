"""FMI 2.0 co-simulation unit: motion generator and trajectory blocks (thesis Figs. C.4–C.7).

Inputs ``q1..3`` (rad), ``qd1..3`` (rad/s). Outputs, computed from the inputs
of the present communication point (inputs set at an earlier point are
extrapolated to the present one with ``q + (t - t_set) qd``, which only a
Jacobi master's reading after a step uses):
``q_ref1..3`` = Phi(s*) (rad), ``qd_ref1..3`` = Phi'(s*) sd (rad/s),
``qdd_ref1..3`` = Phi''(s*) sd^2 + Phi'(s*) sdd (rad/s^2), ``s`` = Pr(q),
``s_ref`` the reference's path coordinate s*, ``sd`` = h(s*), ``segment``
(0-based), ``done`` (the end of the last segment was reached; the reference then
holds the end point at rest); ``q_ff1..3``, ``qd_ff1..3``, ``qdd_ff1..3``, the same
reference where the controller's torque will act: the planned time law followed
from s* for ``lead_steps + 1/2`` steps (the middle of that interval). See
:mod:`irb140.control.motion`: the planned time law moves s* by one step from one
communication point to the next (read after a step, the outputs are those of
the next point with the inputs held).

Parameters: ``scenario``, the scenario as TOML text; or, when it is empty,
``scenario_file``, a path relative to the FMU's resources folder (e.g.
``irb140/scenarios/thesis/hc-s.toml``) or absolute; with neither, the unit plans
``resources/scenario.toml`` (a unit built for an SSP package carries its
scenario there, for hosts that drop String parameters); ``phase_window`` (m),
how far the reference may lead or lag the arm's projection along the path
while it follows the planned time law (0: the thesis's s* = Pr(q)); ``lead_steps``
(Integer), the samples from the measurement to the interval the controller's torque
acts over (its ``timing`` plus its ``delay_steps``); ``timing`` (Integer, 0
Gauss–Seidel; 1 Jacobi: the outputs for the next point are computed at each step,
from that step's inputs extrapolated to the next point, and held).
"""

from __future__ import annotations

import pathlib

from irb140_unit_support import ContractUnit, FmiError, finite, vector

from irb140.binding import core, raise_typed
from irb140.control import motion
from irb140.errors import ScenarioError
from irb140.planning.plans import plan, plan_text
from irb140.scenario import load_scenario

#: The scenario a unit built for a package carries in its resources, used when neither ``scenario``
#: nor ``scenario_file`` is set.
PACKAGED_SCENARIO = "scenario.toml"

OUTPUTS_REAL = (
    vector("q_ref")
    + vector("qd_ref")
    + vector("qdd_ref")
    + ["s", "s_ref", "sd"]
    + vector("q_ff")
    + vector("qd_ff")
    + vector("qdd_ff")
)


class IRB140TrajectoryUnit(ContractUnit):
    """Path-constrained reference for the IRB140 from its measured configuration."""

    author = "irb140-topp"
    description = "IRB140 motion generator: s = Pr(q), sd = h(s*), q* = Phi(s*) and derivatives"
    output_dependencies = {name: vector("q") + vector("qd") for name in OUTPUTS_REAL + ["segment", "done"]}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in vector("q") + vector("qd") + OUTPUTS_REAL:
            setattr(self, name, 0.0)
        self.segment = 0
        self.done = False
        self.scenario = ""
        self.scenario_file = ""
        self.phase_window = motion.PHASE_WINDOW
        self.lead_steps = 0
        self.declare(vector("q"), "input", unit="rad", description="measured joint angle")
        self.declare(
            vector("qd"),
            "input",
            unit="rad/s",
            description="measured joint velocity (extrapolates q to the present point)",
        )
        self.declare(vector("q_ref"), "output", unit="rad", description="Phi(s*)")
        self.declare(vector("qd_ref"), "output", unit="rad/s", description="Phi'(s*) sd")
        self.declare(vector("qdd_ref"), "output", unit="rad/s2", description="Phi''(s*) sd^2 + Phi'(s*) sdd")
        self.declare(["s"], "output", unit="1", description="path coordinate Pr(q) (rad on a circle, m on a line)")
        self.declare(["s_ref"], "output", unit="1", description="the reference's path coordinate s*")
        self.declare(["sd"], "output", unit="1/s", description="path velocity h(s*) (rad/s or m/s)")
        self.declare(
            vector("q_ff"), "output", unit="rad", description="Phi at the planned time law lead_steps + 1/2 steps ahead"
        )
        self.declare(vector("qd_ff"), "output", unit="rad/s", description="its velocity")
        self.declare(vector("qdd_ff"), "output", unit="rad/s2", description="its acceleration")
        self.declare(["segment"], "output", kind=int, description="current segment, 0-based")
        self.declare(["done"], "output", kind=bool, description="end of the last segment reached")
        self.declare(["scenario"], "parameter", kind=str, description="scenario, TOML text")
        self.declare(["scenario_file"], "parameter", kind=str, description="scenario file (resources-relative)")
        self.declare(
            ["phase_window"], "parameter", unit="m", description="largest distance of s* from Pr(q) along the path"
        )
        self.declare_timing()
        self.declare(
            ["lead_steps"],
            "parameter",
            kind=int,
            description="samples from the measurement to the interval the torque acts over (controller timing + delay_steps)",
        )
        self.segments = None
        self.generator = None
        self.pending = None
        self.last_step = 0.0
        self.step_size = self.default_experiment.step_size

    def setup(self):
        finite("phase_window", float(self.phase_window), non_negative=True)
        self.check_timing()
        if not 0 <= int(self.lead_steps) <= 16:
            raise FmiError(
                f"parameter lead_steps = {int(self.lead_steps)} must be a whole number of samples from 0 to 16"
            )
        if self.scenario.strip() and self.scenario_file:
            raise ScenarioError(
                "scenario_file",
                self.scenario_file,
                "is set beside the parameter 'scenario' (the TOML text): set one of them",
            )
        if self.scenario.strip():
            # A plan of the same text made earlier in this process (an in-process host that
            # planned it too) is reused.
            planned = plan_text(self.scenario, "scenario", source="parameter scenario")
        elif self.scenario_file:
            file = pathlib.Path(self.scenario_file)
            if not file.is_absolute() and self.resources is not None:
                file = pathlib.Path(self.resources) / file
            planned = plan(load_scenario(file))
        elif self.resources is not None and (pathlib.Path(self.resources) / PACKAGED_SCENARIO).is_file():
            # A unit built for a package carries its scenario (hosts that drop String parameters).
            file = pathlib.Path(self.resources) / PACKAGED_SCENARIO
            planned = plan_text(file.read_text(encoding="utf-8"), "scenario", source=f"resources/{PACKAGED_SCENARIO}")
        else:
            raise ScenarioError(
                "scenario",
                "",
                "set the parameter 'scenario' (TOML text) or 'scenario_file', "
                f"or build the unit with resources/{PACKAGED_SCENARIO}",
            )
        self.segments = motion.segments_of(planned)
        # The core's generator over the plan and its memory: (segment, s, done, timed, s_ref).
        self.generator = (0, self.segments[0].s_start, False, False, 0.0)
        self.last_step = 0.0

    def compute_outputs(self):
        # The time law moves s* by the time since the last communication point (none at the first).
        # Inputs are extrapolated to the unit's time with their derivative qd (as FMI input
        # derivatives would be): a Jacobi master reads the next point's outputs before it sets
        # that point's inputs; a Gauss-Seidel master sets them first (age 0).
        age = self.input_age
        q = (
            (self.q1 + age * self.qd1, self.q2 + age * self.qd2, self.q3 + age * self.qd3)
            if age > 0.0
            else (self.q1, self.q2, self.q3)
        )
        lead = (int(self.lead_steps) + 0.5) * self.step_size
        try:
            ref, self.pending = core.motion_reference(
                self.segments.motion, self.generator, q, self.last_step, float(self.phase_window), lead
            )
        except core.CoreError as err:
            raise_typed(err, f"the reference at q = {tuple(q)!r}")
        (
            (self.q_ref1, self.q_ref2, self.q_ref3),
            (self.qd_ref1, self.qd_ref2, self.qd_ref3),
            (self.qdd_ref1, self.qdd_ref2, self.qdd_ref3),
            self.s,
            self.sd,
            _,
            self.segment,
            self.done,
            self.s_ref,
            (self.q_ff1, self.q_ff2, self.q_ff3),
            (self.qd_ff1, self.qd_ff2, self.qd_ff3),
            (self.qdd_ff1, self.qdd_ff2, self.qdd_ff3),
        ) = ref

    def advance(self, current_time, step_size):
        self.generator = self.pending  # the state of the point just computed (outputs are fresh)
        self.last_step = self.step_size = step_size
        return True
