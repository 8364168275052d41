"""Planning: velocity profiles ṡ = h(s) along joint paths, and the plan of a scenario.

* :mod:`.profiles` — the thesis's spline profiles, bound curves, the planned period;
* :mod:`.topp` — time-optimal profiles under velocity, acceleration and torque limits;
* :mod:`.plans` — a scenario's plan: per segment the joint path, the profile, its period and its
  bound check (:func:`plan`, :func:`plan_text`).
"""

from irb140.planning.plans import Plan, SegmentPlan, plan, plan_text

__all__ = ["Plan", "SegmentPlan", "plan", "plan_text"]
