"""FMI 2.0 co-simulation unit: motion generator and trajectory blocks (thesis Figs. C.4–C.7).

Inputs ``q1..3`` (rad), ``qd1..3`` (rad/s; accepted for a uniform contract,
unused). Outputs, computed from the inputs of the current step:
``q_ref1..3`` = Phi(s) (rad), ``qd_ref1..3`` = Phi'(s) sd (rad/s),
``qdd_ref1..3`` = Phi''(s) sd^2 + Phi'(s) sdd (rad/s^2), ``s`` = Pr(q),
``s_ref`` the reference's path coordinate s*, ``sd`` = h(s*), ``segment``
(0-based), ``done`` (the end of the last segment was reached). See
:mod:`irb140.motion`.

Parameters: ``scenario``, the scenario as TOML text; or, when it is empty,
``scenario_file``, a path relative to the FMU's resources folder (e.g.
``irb140/scenarios/thesis/hc-s.toml``) or absolute; ``phase_window`` (m),
how far the reference may lead or lag the arm's projection along the path
while it follows the planned time law (0: the thesis's s* = Pr(q)).
"""

from __future__ import annotations

import pathlib

from irb140_unit_support import FastRealAccess, check_library, guarded_init, guarded_step, register, vector
from pythonfmu import Fmi2Slave

from irb140 import motion
from irb140.errors import ScenarioError
from irb140.planning import plan
from irb140.scenario import load_scenario, loads_scenario

OUTPUTS_REAL = vector("q_ref") + vector("qd_ref") + vector("qdd_ref") + ["s", "s_ref", "sd"]


class IRB140TrajectoryUnit(FastRealAccess, Fmi2Slave):
    """Path-constrained reference for the IRB140 from its measured configuration."""

    author = "irb140-topp"
    description = "IRB140 motion generator: s = Pr(q), sd = h(s), q* = Phi(s) and derivatives"
    output_dependencies = {name: vector("q") for name in OUTPUTS_REAL + ["segment", "done"]}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.build = check_library(self.resources)
        for name in vector("q") + vector("qd") + OUTPUTS_REAL:
            setattr(self, name, 0.0)
        self.segment = 0
        self.done = False
        self.scenario = ""
        self.scenario_file = ""
        self.phase_window = motion.PHASE_WINDOW
        register(self, vector("q"), "input", description="measured joint angle, rad")
        register(self, vector("qd"), "input", description="measured joint velocity, rad/s (unused)")
        register(self, vector("q_ref"), "output", description="Phi(s), rad")
        register(self, vector("qd_ref"), "output", description="Phi'(s) sd, rad/s")
        register(self, vector("qdd_ref"), "output", description="Phi''(s) sd^2 + Phi'(s) sdd, rad/s^2")
        register(self, ["s"], "output", description="path coordinate Pr(q)")
        register(self, ["s_ref"], "output", description="the reference's path coordinate s*")
        register(self, ["sd"], "output", description="path velocity h(s*)")
        register(self, ["segment"], "output", kind=int, description="current segment, 0-based")
        register(self, ["done"], "output", kind=bool, description="end of the last segment reached")
        register(self, ["scenario"], "parameter", kind=str, description="scenario, TOML text")
        register(self, ["scenario_file"], "parameter", kind=str, description="scenario file (resources-relative)")
        register(self, ["phase_window"], "parameter", description="largest distance of s* from Pr(q) along the path, m")
        self.segments = None
        self.generator = None

    @guarded_init
    def exit_initialization_mode(self):
        import math

        window = float(self.phase_window)
        if not (math.isfinite(window) and window >= 0.0):
            raise ScenarioError("phase_window", window, "must be a non-negative distance in m")
        if self.scenario.strip():
            scenario = loads_scenario(self.scenario, "scenario", source="parameter scenario")
        elif self.scenario_file:
            file = pathlib.Path(self.scenario_file)
            if not file.is_absolute() and self.resources is not None:
                file = pathlib.Path(self.resources) / file
            scenario = load_scenario(file)
        else:
            raise ScenarioError("scenario", "", "set the parameter 'scenario' (TOML text) or 'scenario_file'")
        self.segments = motion.segments_of(plan(scenario))
        self.generator = motion.initial_state(self.segments)
        # Outputs for the inputs known at initialisation, without committing the generator's
        # memory: a host may initialise before it has propagated the measured q.
        self._update(0.0, commit=False)

    def _update(self, dt, commit=True):
        ref, state = motion.reference(self.segments, self.generator, (self.q1, self.q2, self.q3), dt,
                                      float(self.phase_window))
        if commit:
            self.generator = state
        self.q_ref1, self.q_ref2, self.q_ref3 = ref.q
        self.qd_ref1, self.qd_ref2, self.qd_ref3 = ref.qd
        self.qdd_ref1, self.qdd_ref2, self.qdd_ref3 = ref.qdd
        self.s, self.s_ref, self.sd, self.segment, self.done = ref.s, ref.s_ref, ref.sd, ref.segment, ref.done

    @guarded_step
    def do_step(self, current_time, step_size):
        self._update(step_size)
        return True
