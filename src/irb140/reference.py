"""Results published in the thesis, for comparison in reports and tests.

Transcribed from M. N. Røv (NTNU 2014); the table or section is named beside
each. The project never reads the thesis at run time.
"""

from __future__ import annotations

#: Table 5.1 / eqs. (4.33)-(4.60): planned periods (s). Columns: f boundary/boundary,
#: s zero/zero, v zero/boundary, r boundary/zero. Eq. 4.57 prints 0.1441163069 for
#: sl-f, but the listed points integrate to 0.1428386517 (the Maple appendix agrees).
TABLE_5_1 = {
    "hc": {"f": 0.9178941914, "s": 1.559323510, "v": 1.238609000, "r": 1.238609000},
    "vc": {"f": 0.6407211965, "s": 1.454589090, "v": 1.047656910, "r": 1.047656910},
    "sl": {"f": 0.1428386517, "s": 0.3807147146, "v": 0.2546097936, "r": 0.2712823391},
}

#: Eq. 4.57 as printed (s): the sl-f period the text states, not the one its points give.
EQ_4_57_PRINTED = 0.1441163069

#: Table 5.2: simulated periods (s), two decimals.
TABLE_5_2 = {
    "hc": {"f": 0.90, "s": 1.50, "v": 1.23, "r": 1.09},
    "vc": {"f": 0.66, "s": 1.34, "v": 1.08, "r": 1.04},
    "sl": {"f": 0.14, "s": 0.36, "v": 0.26, "r": 0.26},
}

#: Section 5.2: peak joint tracking errors (rad).
TRACKING_5_2 = {"hc-s": 0.0002, "vc-s": 0.0008, "sl-s": 5e-05, "hc-f initial spike": 0.035, "sl-f joint 2": 0.03}

#: Table A.1-A.5 (Appendix A.6): spline points (s, sd) with boundary-level ends;
#: "zero" ends are entered as 0.001 (Maple appendix).
ZERO_END_VELOCITY = 0.001

CASES = ("f", "s", "v", "r")
PATHS = ("hc", "vc", "sl")

#: Section 6.2: connected segments, simulated and planned periods (s), peak error (rad) where stated.
CHAPTER_6 = {
    "hc+sl/zero": {"simulated": 1.728, "planned": 1.940, "tracking": "tracks (error spike 0.0022 rad on q2)"},
    "hc+sl/boundary": {"simulated": 1.434, "planned": 1.509, "tracking": "fails: joint 1 leaves the path"},
    "vc+sl/zero": {"simulated": 1.636, "planned": 1.835, "tracking": "tracks"},
    "vc+sl/boundary": {"simulated": 1.262, "planned": 1.319, "tracking": "fails: joint 1 leaves the path"},
    "hc+vc/zero": {"simulated": 2.909, "planned": 3.014, "tracking": "tracks (0.0002 rad)"},
    "hc+vc/boundary": {"simulated": 2.057, "planned": 2.286, "tracking": "tracks (spike 0.0045 rad)"},
}

#: Section 7.2: hc -> transition arc -> sl. The thesis states the period (s) and the
#: deviation (m) for r_t = 0.04 m only (zero start, zero end, boundary through the arc),
#: and 1.045 s (planned 1.044 s) with boundary-level velocity everywhere.
CHAPTER_7 = {
    "r_t=0.04": {"simulated": 1.4476, "task_space_deviation_m": 0.04},
    "r_t=0.04/boundary": {"simulated": 1.045, "planned": 1.044},
}
CHAPTER_7_RADII = ("0.03", "0.035", "0.04", "0.08")
