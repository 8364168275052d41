"""Every numerical tolerance of the library, named, with the reason for its value.

Modules import their tolerances from here, so that a reader finds them in one place and a
change to one is a change everywhere it is used.
"""

from __future__ import annotations

# -- Geometry and scenarios -------------------------------------------------------------------

#: Largest gap between consecutive segments (m): a third of the IRB140's 0.03 mm position
#: repeatability, and ten times the 1.06e-6 m the thesis's own knots at +-3.14159 (not +-pi)
#: leave between its circles, so that its presets join as written.
MEET_TOLERANCE = 1e-5

#: Corners whose tangents differ by less than this (rad) are smooth: nothing to round.
SMOOTH_ANGLE = 1e-6

#: Shortest vector accepted as a direction (m or unitless); shorter ones are taken as zero.
MIN_DIRECTION_NORM = 1e-9

#: Smallest sine of the angle between a circle's ``zero_direction`` and its normal (about
#: 0.6 degree): below it the direction's in-plane part is mostly rounding.
MIN_DIRECTION_SINE = 1e-2

#: Smallest sine of the angle at the first of three points on an arc; below it they are taken
#: as one line (the circle's radius would exceed a million times their spacing).
MIN_COLLINEAR_SINE = 1e-6

#: Tolerance on the joint limits (rad): a configuration this close to a limit is accepted.
LIMIT_TOLERANCE = 1e-9

# -- The time-optimal planner -------------------------------------------------------------------

#: Relative size below which a row's u or x coefficient counts as zero (keeps rounding from
#: giving a row a sign it does not have, or emptying a set).
EPS = 1e-12

#: The limits are planned this far (relative) inside their values: what the refinement leaves
#: between sub-samples (third order in their spacing) stays within the true limits.
MARGIN = 1e-5

#: The jerk-limited planner's margin: its pieces (sdd linear, x quadratic in s) bulge between
#: samples by up to about 1e-4 of a limit on long acceleration-limited stretches; planning that far
#: inside keeps those bulges within the limits without a cut for each (the period pays < 5e-5).
JERK_MARGIN = 1e-4

#: Relative and absolute slack when two ends of a set, or a value and its set, are compared:
#: the ends come from different sums of the same rows and differ by rounding (about 1e3 ulps).
SET_REL = 1e-9
SET_ABS = 1e-12

#: Slack of the closed-form controllable-set test (its terms are one product each: a few ulps).
STEP_REL = 1e-12
STEP_ABS = 1e-15

#: A row with no (x, u) terms that demands less than ``-EMPTY_ROW`` makes its stage empty (a
#: row ``0 <= c`` with c a rounding-size negative number does not).
EMPTY_ROW = 1e-9

#: Newton's test of the projection edge: phi is known to ``NEWTON_REL`` of its terms' size plus
#: ``NEWTON_X`` of the slope times x (the resolution of x).
NEWTON_REL = 1e-12
NEWTON_X = 1e-14

#: A row whose (x, u) coefficients are below ``NULL_ROW`` times its bound, or below
#: ``NULL_SCALE`` in all, has no (x, u) terms (x and u are far below 1e100).
NULL_ROW = 1e-100
NULL_SCALE = 1e-150

#: Floor on |phi'| where the velocity bound divides by it (its reciprocal is 1e300: no bound).
TINY = 1e-300

#: A start velocity squared below this (path units^2/s^2) is a start from rest.
REST = 1e-12
