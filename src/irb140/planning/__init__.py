"""Planning: velocity profiles ṡ = h(s) along joint paths, and the plan of a scenario.

* :mod:`.profiles` — the thesis's spline profiles, bound curves, the planned period;
* :mod:`.topp` — time-optimal profiles under velocity, acceleration, torque, tool and jerk limits;
* :mod:`.segments` — from a scenario as written to the motion as planned (profiles solved,
  corners rounded);
* :mod:`.plans` — a scenario's plan: per segment the joint path, the profile, its period and its
  bound check (:func:`~irb140.planning.plans.plan`; ``irb140.plan`` from a file).

The package imports none of them itself: :mod:`irb140.scenario` builds spline profiles from
:mod:`.profiles` while :mod:`.plans` plans scenarios.
"""
