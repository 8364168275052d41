"""Closed-form M(q), C(q, qd), G(q) of the 3-DOF IRB140.

GENERATED FILE, DO NOT EDIT. Regenerate with ``python -m irb140.model.dynamics_codegen``
(generator: src/irb140/dynamics_codegen.py, from the recursive Newton-Euler
algorithm in src/irb140/newton_euler.py; sympy 1.14.0).

Arguments: ``q``, ``qd`` sequences of 3 float (rad, rad/s); ``p`` the 35-number
parameter vector of ``RobotParameters.dynamic_vector()`` (SI units). With
``cos=numpy.cos, sin=numpy.sin`` the joint values may be arrays: every entry of
the result is then an array (or a constant 0) over the samples.
"""

from math import cos, sin


def mass_matrix(q, p, cos=cos, sin=sin):
    """Joint-space inertia matrix M(q) (kg m^2)."""
    q1, q2, q3 = q
    (a1, a2, a3, d1, g, m1, cx1, cy1, cz1, Ixx1, Ixy1, Ixz1, Iyy1, Iyz1, Izz1, m2, cx2, cy2, cz2, Ixx2, Ixy2, Ixz2, Iyy2, Iyz2, Izz2, m3, cx3, cy3, cz3, Ixx3, Ixy3, Ixz3, Iyy3, Iyz3, Izz3) = p
    x0 = a1**2
    x1 = cos(q2)
    x2 = x1**2
    x3 = sin(q2)
    x4 = x3**2
    x5 = 2*x3
    x6 = x1*x5
    x7 = a2*m3
    x8 = a1*x5
    x9 = cx2*m2
    x10 = 2*a1
    x11 = a2**2*m3
    x12 = cx2**2*m2
    x13 = cy2**2*m2
    x14 = cz2**2*m2
    x15 = sin(q3)
    x16 = x15*x3
    x17 = m3*x10
    x18 = cx3*x17
    x19 = cos(q3)
    x20 = x1*x19
    x21 = x19*x3
    x22 = cy3*x17
    x23 = x1*x15
    x24 = x19**2
    x25 = x24*x4
    x26 = x15**2
    x27 = x2*x26
    x28 = x26*x4
    x29 = x2*x24
    x30 = Ixy3*x6
    x31 = 2*x4
    x32 = x19*x31
    x33 = Ixy3*x15
    x34 = 2*x19*x2
    x35 = 2*x16
    x36 = x20*x35
    x37 = cx3*x15
    x38 = x37*x7
    x39 = cy3*x7
    x40 = x19*x39
    x41 = x1*x7
    x42 = cx3**2*m3
    x43 = cy3**2*m3
    x44 = cz3**2*m3
    x45 = cy3*m3
    x46 = cx3*x45*x6
    x47 = x37*x45
    x48 = cz3*x41
    x49 = Ixz3*x21 + Ixz3*x23 - Iyz3*x15*x3 + Iyz3*x20 - cx3*cz3*m3*x1*x15 - cx3*cz3*m3*x19*x3 - cy3*cz3*m3*x1*x19 + cy3*cz3*m3*x16
    x50 = Ixz2*x1 - Iyz2*x3 - cx2*cz2*m2*x1 + cy2*cz2*m2*x3 - x24*x48 - x26*x48 - x49
    x51 = -x49
    x52 = Izz3 + x42 + x43
    x53 = -x38 - x40 + x52
    return (
        (Ixx2*x2 + Ixx3*x25 + Ixx3*x27 + Ixx3*x36 - Ixy2*x6 + Iyy1 + Iyy2*x4 + Iyy3*x28 + Iyy3*x29 - Iyy3*x36 + cx1**2*m1 + 2*cx3*x21*x41 + cy2*m2*x1*x10 + cy2*x6*x9 + cz1**2*m1 + m2*x0 + m3*x0 - x1*x35*x39 + x11*x4 + x12*x4 + x13*x2 + x14*x2 + x14*x4 - x16*x18 + x18*x20 - x21*x22 - x22*x23 + x24*x30 - x24*x46 + x25*x43 + x25*x44 - x26*x30 + x26*x46 + x27*x43 + x27*x44 + x28*x42 + x28*x44 + x29*x42 + x29*x44 - x31*x38 - x31*x40 - x32*x33 + x32*x47 + x33*x34 - x34*x47 - x36*x42 + x36*x43 + x7*x8 + x8*x9, x50, x51),
        (x50, Izz2 + x11*x24 + x11*x26 + x12 + x13 - 2*x38 - 2*x40 + x52, x53),
        (x51, x53, x52),
    )


def coriolis_matrix(q, qd, p, cos=cos, sin=sin):
    """Christoffel-consistent Coriolis/centrifugal matrix C(q, qd) (kg m^2/s)."""
    q1, q2, q3 = q
    qd1, qd2, qd3 = qd
    (a1, a2, a3, d1, g, m1, cx1, cy1, cz1, Ixx1, Ixy1, Ixz1, Iyy1, Iyz1, Izz1, m2, cx2, cy2, cz2, Ixx2, Ixy2, Ixz2, Iyy2, Iyz2, Izz2, m3, cx3, cy3, cz3, Ixx3, Ixy3, Ixz3, Iyy3, Iyz3, Izz3) = p
    x0 = cos(q2)
    x1 = x0**2
    x2 = Ixy2*x1
    x3 = sin(q2)
    x4 = qd2*x3
    x5 = x0*x4
    x6 = cy2*m2
    x7 = a1*x4
    x8 = x3**2
    x9 = cx2*x6
    x10 = x8*x9
    x11 = cos(q3)
    x12 = cx3*x11
    x13 = qd2*x0
    x14 = a1*x13
    x15 = sin(q3)
    x16 = cx3*x15
    x17 = m3*x16
    x18 = qd3*x12
    x19 = a1*x3
    x20 = m3*x19
    x21 = qd3*x0
    x22 = a1*x21
    x23 = cy3*x11
    x24 = m3*x23
    x25 = cy2**2
    x26 = x11**2
    x27 = Ixy3*x8
    x28 = x26*x27
    x29 = x15**2
    x30 = Ixy3*x1
    x31 = x29*x30
    x32 = x11*x15
    x33 = Ixx3*x32
    x34 = x33*x8
    x35 = x0*x3
    x36 = Ixx3*x35
    x37 = x29*x36
    x38 = Iyy3*x32
    x39 = x1*x38
    x40 = Iyy3*x35
    x41 = x26*x40
    x42 = a2**2
    x43 = cx2**2
    x44 = qd2*x12
    x45 = a2*m3
    x46 = cy3*x15
    x47 = qd3*x45
    x48 = x35*x47
    x49 = 4*Ixy3*x32
    x50 = x35*x49
    x51 = 2*x45*x5
    x52 = cx3*cy3
    x53 = m3*x8
    x54 = x52*x53
    x55 = x29*x54
    x56 = m3*x1
    x57 = x52*x56
    x58 = x26*x57
    x59 = cx3**2
    x60 = m3*x5
    x61 = x32*x59
    x62 = x56*x61
    x63 = m3*x35
    x64 = x59*x63
    x65 = x26*x64
    x66 = cy3**2
    x67 = x32*x66
    x68 = x53*x67
    x69 = x63*x66
    x70 = x29*x69
    x71 = Ixx2*x35
    x72 = x19*x6
    x73 = m2*x35
    x74 = x25*x73
    x75 = x45*x46
    x76 = x1*x75
    x77 = x35*x45
    x78 = x16*x77
    x79 = qd1*x78
    x80 = x23*x77
    x81 = qd1*x80
    x82 = Ixz3*x11
    x83 = a1*x0
    x84 = m3*x83
    x85 = x16*x84
    x86 = x12*x20
    x87 = x23*x84
    x88 = x12*x45
    x89 = x8*x88
    x90 = cz3*x4
    x91 = cz3*qd3*x3
    x92 = cz3*m3
    x93 = -Ixx3*qd1*x0*x26*x3 - Ixx3*qd1*x1*x11*x15 - Ixy3*qd1*x1*x26 - Ixy3*qd1*x29*x8 - Ixz3*qd2*x15*x3 - Ixz3*qd3*x15*x3 - Iyy3*qd1*x0*x29*x3 - Iyy3*qd1*x11*x15*x8 - Iyz3*qd2*x0*x15 - Iyz3*qd2*x11*x3 - Iyz3*qd3*x0*x15 - Iyz3*qd3*x11*x3 - a1*cy3*m3*qd1*x15*x3 - a2*cy3*m3*qd1*x15*x8 - 4*cx3*cy3*m3*qd1*x0*x11*x15*x3 - cx3*cy3*m3*qd1*x1*x29 - cx3*cy3*m3*qd1*x26*x8 - cx3*cz3*m3*qd2*x0*x11 - cx3*cz3*m3*qd3*x0*x11 - m3*qd1*x0*x26*x3*x66 - m3*qd1*x0*x29*x3*x59 - m3*qd1*x1*x11*x15*x66 - m3*qd1*x11*x15*x59*x8 + qd1*x28 + qd1*x31 + qd1*x34 + qd1*x37 + qd1*x39 + qd1*x41 + qd1*x50 + qd1*x55 + qd1*x58 + qd1*x62 + qd1*x65 + qd1*x68 + qd1*x70 + qd1*x85 + qd1*x86 + qd1*x87 + qd1*x89 + qd3*x0*x46*x92 + x13*x46*x92 + x13*x82 + x17*x90 + x17*x91 + x21*x82 + x24*x90 + x24*x91
    x94 = -x1*x33 - 4*x12*x46*x63 - x20*x46 - x26*x30 - x26*x36 - x26*x54 - x26*x69 - x27*x29 + x28 - x29*x40 - x29*x57 - x29*x64 + x31 + x34 + x37 - x38*x8 + x39 + x41 + x50 - x53*x61 + x55 - x56*x67 + x58 + x62 + x65 + x68 + x70 - x75*x8 + x85 + x86 + x87 + x89
    x95 = -cy3*x15 + x12
    return (
        (-Ixx2*x5 + Ixx3*qd2*x0*x26*x3 + Ixx3*qd2*x1*x11*x15 + Ixx3*qd3*x0*x26*x3 + Ixx3*qd3*x1*x11*x15 - Ixx3*x29*x5 + Ixy2*qd2*x8 + Ixy3*qd2*x1*x26 + Ixy3*qd2*x29*x8 + Ixy3*qd3*x1*x26 + Ixy3*qd3*x29*x8 + Iyy2*qd2*x0*x3 + Iyy3*qd2*x0*x29*x3 + Iyy3*qd2*x11*x15*x8 + Iyy3*qd3*x0*x29*x3 + Iyy3*qd3*x11*x15*x8 - Iyy3*x26*x5 + a1*a2*m3*qd2*x0 + a1*cx2*m2*qd2*x0 + a1*cy3*m3*qd2*x15*x3 + a1*cy3*m3*qd3*x15*x3 + a2*cx3*m3*qd2*x1*x11 + a2*cy3*m3*qd2*x15*x8 + a2*cy3*m3*qd3*x15*x8 + cx2*cy2*m2*qd2*x1 + 4*cx3*cy3*m3*qd2*x0*x11*x15*x3 + cx3*cy3*m3*qd2*x1*x29 + cx3*cy3*m3*qd2*x26*x8 + 4*cx3*cy3*m3*qd3*x0*x11*x15*x3 + cx3*cy3*m3*qd3*x1*x29 + cx3*cy3*m3*qd3*x26*x8 + m2*qd2*x0*x3*x43 - m2*x25*x5 + m3*qd2*x0*x26*x3*x66 + m3*qd2*x0*x29*x3*x59 + m3*qd2*x0*x3*x42 + m3*qd2*x1*x11*x15*x66 + m3*qd2*x11*x15*x59*x8 + m3*qd3*x0*x26*x3*x66 + m3*qd3*x0*x29*x3*x59 + m3*qd3*x1*x11*x15*x66 + m3*qd3*x11*x15*x59*x8 - m3*x12*x7 - qd2*x1*x45*x46 - qd2*x10 - qd2*x2 - qd2*x28 - qd2*x31 - qd2*x34 - qd2*x39 - qd2*x55 - qd2*x58 - qd2*x62 - qd2*x68 - qd3*x28 - qd3*x31 - qd3*x34 - qd3*x37 - qd3*x39 - qd3*x41 - qd3*x50 - qd3*x55 - qd3*x58 - qd3*x62 - qd3*x65 - qd3*x68 - qd3*x70 - x14*x17 - x14*x24 - x16*x48 - x16*x51 - x17*x22 - x18*x20 - x18*x45*x8 - x22*x24 - x23*x48 - x23*x51 - x26*x59*x60 - x29*x60*x66 - x44*x45*x8 - x49*x5 - x6*x7, Ixy2*qd1*x8 - Ixz2*x4 + Iyy2*qd1*x0*x3 - Iyz2*x13 + a1*a2*m3*qd1*x0 + a1*cx2*m2*qd1*x0 + a2*cx3*m3*qd1*x1*x11 + a2*cz3*m3*qd2*x26*x3 + a2*cz3*m3*qd2*x29*x3 + cx2*cy2*m2*qd1*x1 + cx2*cz2*m2*qd2*x3 + cy2*cz2*m2*qd2*x0 + m2*qd1*x0*x3*x43 + m3*qd1*x0*x3*x42 - qd1*x10 - qd1*x2 - qd1*x71 - qd1*x72 - qd1*x74 - qd1*x76 - 2*x79 - 2*x81 - x93, -x79 - x81 - x93),
        (qd1*(-Ixy2*x8 - Iyy2*x35 - cx2*m2*x83 - m3*x35*x42 - x1*x88 - x1*x9 + x10 + x2 - x43*x73 - x45*x83 + x71 + x72 + x74 + x76 + 2*x78 + 2*x80 + x94), -x47*x95, x45*(cy3*qd2*x15 + cy3*qd3*x15 - x18 - x44)),
        (qd1*(x78 + x80 + x94), qd2*x45*x95, 0),
    )


def gravity(q, p, cos=cos, sin=sin):
    """Gravity torques G(q) (N m)."""
    q1, q2, q3 = q
    (a1, a2, a3, d1, g, m1, cx1, cy1, cz1, Ixx1, Ixy1, Ixz1, Iyy1, Iyz1, Izz1, m2, cx2, cy2, cz2, Ixx2, Ixy2, Ixz2, Iyy2, Iyz2, Izz2, m3, cx3, cy3, cz3, Ixx3, Ixy3, Ixz3, Iyy3, Iyz3, Izz3) = p
    x0 = sin(q2)
    x1 = cos(q2)
    x2 = cos(q3)
    x3 = cx3*x1*x2
    x4 = sin(q3)
    x5 = a2*m3*x0
    return (0, g*(-cx2*m2*x0 + cx3*m3*x0*x4 - cy2*m2*x1 + cy3*m3*x0*x2 + cy3*m3*x1*x4 - m3*x3 - x2**2*x5 - x4**2*x5), g*m3*(cx3*x0*x4 + cy3*x0*x2 + cy3*x1*x4 - x3))


def mass_matrix_and_bias(q, qd, p, cos=cos, sin=sin):
    """M(q) (kg m^2) and the bias C(q, qd) qd + G(q) (N m), sharing subexpressions."""
    q1, q2, q3 = q
    qd1, qd2, qd3 = qd
    (a1, a2, a3, d1, g, m1, cx1, cy1, cz1, Ixx1, Ixy1, Ixz1, Iyy1, Iyz1, Izz1, m2, cx2, cy2, cz2, Ixx2, Ixy2, Ixz2, Iyy2, Iyz2, Izz2, m3, cx3, cy3, cz3, Ixx3, Ixy3, Ixz3, Iyy3, Iyz3, Izz3) = p
    x0 = a1**2
    x1 = cos(q2)
    x2 = x1**2
    x3 = sin(q2)
    x4 = x3**2
    x5 = 2*x1
    x6 = x3*x5
    x7 = a2*x3
    x8 = 2*a1
    x9 = cx2*x3
    x10 = m2*x8
    x11 = cy2*x1
    x12 = a2**2*m3
    x13 = cx2**2*m2
    x14 = cy2**2*m2
    x15 = cz2**2*m2
    x16 = sin(q3)
    x17 = x16*x3
    x18 = cx3*m3
    x19 = x18*x8
    x20 = cos(q3)
    x21 = x1*x20
    x22 = x20*x3
    x23 = cy3*m3
    x24 = x23*x8
    x25 = x1*x16
    x26 = x20**2
    x27 = x26*x4
    x28 = x16**2
    x29 = x2*x28
    x30 = x28*x4
    x31 = x2*x26
    x32 = Ixy3*x6
    x33 = 2*x20
    x34 = x33*x4
    x35 = Ixy3*x16
    x36 = x2*x33
    x37 = 2*x21
    x38 = x17*x37
    x39 = x16*x18
    x40 = a2*x4
    x41 = 2*x40
    x42 = x20*x23
    x43 = a2*x5
    x44 = cx3**2*m3
    x45 = cy3**2*m3
    x46 = cz3**2*m3
    x47 = cy3*x18*x6
    x48 = cy3*x39
    x49 = Iyz2*x3
    x50 = a2*cz3*m3*x1
    x51 = Ixz3*x22 + Ixz3*x25 - Iyz3*x16*x3 + Iyz3*x21 - cx3*cz3*m3*x1*x16 - cx3*cz3*m3*x20*x3 - cy3*cz3*m3*x1*x20 + cz3*x17*x23
    x52 = Ixz2*x1 - cx2*cz2*m2*x1 + cy2*cz2*m2*x3 - x26*x50 - x28*x50 - x49 - x51
    x53 = -x51
    x54 = a2*x39
    x55 = a2*x42
    x56 = Izz3 + x44 + x45
    x57 = -x54 - x55 + x56
    x58 = cx2*qd2
    x59 = cy2*qd2
    x60 = cz2*qd1
    x61 = x1*x60
    x62 = x58 - x61
    x63 = x3*x60 + x59
    x64 = x22 + x25
    x65 = qd2*x22 + qd2*x25 + qd3*x64
    x66 = x17 - x21
    x67 = qd2*x17 - qd2*x21 + qd3*x66
    x68 = qd2 + qd3
    x69 = cz3*qd1
    x70 = cx3*x68 + x64*x69
    x71 = cy3*x68 - cz3*qd1*x66
    x72 = m3*(-cx3*x65 + cy3*x67 + qd2*x43 - x64*x70 + x66*x71)
    x73 = m2*(x1*x58 + x1*x62 - x3*x59 - x3*x63) + x72
    x74 = qd1*x73
    x75 = g*m2
    x76 = qd1**2
    x77 = x3*x76
    x78 = a1*x77
    x79 = x11 + x9
    x80 = x76*(a1 + x7)
    x81 = a2*qd2**2 + x40*x76 + x78
    x82 = x76*(cx3*x66 + cy3*x64)
    x83 = -cz3*qd1*x65 + g*x64 - x16*x81 + x21*x80 + x66*x82 + x68*x70
    x84 = m3*x83
    x85 = x25*x80
    x86 = x20*x81
    x87 = -x68*x71
    x88 = x67*x69
    x89 = x64*x82
    x90 = -g*x66 - x85 - x86 - x87 + x88 + x89
    x91 = m3*x90
    x92 = -m2*(qd2*x61 + qd2*x62 + x77*x79 + x78) + x1*x75 + x16*x84 + x20*x91
    x93 = x1*x76
    x94 = -x83
    x95 = x20*x94
    x96 = -x90
    x97 = x16*x96
    x98 = -m2*(-a1*x93 + cz2*qd1*qd2*x3 - qd2*x63 - x79*x93) - m3*x95 + m3*x97 + x3*x75
    x99 = x1*x98 - x3*x92
    x100 = qd1*x3
    x101 = Ixy2*x100
    x102 = qd1*x1
    x103 = Ixz2*qd2
    x104 = Ixx2*x102 - x101 + x103
    x105 = Ixz2*qd1*x1 + Izz2*qd2 - qd1*x49
    x106 = a2 - cx2
    x107 = qd1*x72
    x108 = x16*x94 + x20*x96
    x109 = cz2*m3
    x110 = Iyy3*qd1
    x111 = Ixy3*qd1
    x112 = qd1*x64
    x113 = -Ixx3*x112 + Ixz3*x68 + x111*x66
    x114 = qd1*x66
    x115 = -Ixz3*x112 + Iyz3*x114 + Izz3*x68
    x116 = -cx3*x107 - cz3*x84 + x110*x65 + x111*x67 + x112*x115 + x113*x68
    x117 = qd1*x67
    x118 = Iyz3*x68 + x110*x66 - x111*x64
    x119 = Ixx3*x117 + cy3*x107 + cz3*x91 + x111*x65 + x114*x115 - x118*x68
    x120 = Ixy2*x102
    x121 = Iyz2*qd2
    x122 = -Iyy2*x100 + x120 + x121
    x123 = -x95 + x97
    x124 = x112*x118
    x125 = x113*x114
    return (
        (
            (Ixx2*x2 + Ixx3*x27 + Ixx3*x29 + Ixx3*x38 - Ixy2*x6 + Iyy1 + Iyy2*x4 + Iyy3*x30 + Iyy3*x31 - Iyy3*x38 + cx1**2*m1 + cz1**2*m1 + m2*x0 + 2*m2*x11*x9 + m3*x0 + m3*x7*x8 + x10*x11 + x10*x9 + x12*x4 + x13*x4 + x14*x2 + x15*x2 + x15*x4 - x17*x19 - x17*x23*x43 + x18*x37*x7 + x19*x21 - x22*x24 - x24*x25 + x26*x32 - x26*x47 + x27*x45 + x27*x46 - x28*x32 + x28*x47 + x29*x45 + x29*x46 + x30*x44 + x30*x46 + x31*x44 + x31*x46 - x34*x35 + x34*x48 + x35*x36 - x36*x48 - x38*x44 + x38*x45 - x39*x41 - x41*x42, x52, x53),
            (x52, Izz2 + x12*x26 + x12*x28 + x13 + x14 - 2*x54 - 2*x55 + x56, x57),
            (x53, x57, x56),
        ),
        (cx1*qd1*(-cz1*m1*qd1 + x73) - cz1*x99 + cz1*(cx1*m1*x76 + x99) - x1*(Ixx2*qd2*x100 + cy2*x107 - cy2*x74 - cz2*x98 + qd2*x120 + qd2*x122 + x100*x105 + x109*x123 + x116*x20 + x119*x16) + x3*(Iyy2*qd2*x102 + cx2*x74 - cz2*x92 + qd2*x101 - qd2*x104 + x102*x105 + x106*x107 - x108*x109 + x116*x16 - x119*x20) + x74*(a1 - cx1), Ixz3*qd1*x67 + Iyz3*qd1*x65 - cx2*x98 - cx3*x91 - cy2*m3*x108 - cy2*x92 + cy3*m3*x83 - m3*x106*x123 + qd1*x1*x122 + qd1*x104*x3 - x100*x103 - x102*x121 - x124 - x125, Ixz3*x117 + Iyz3*qd1*x65 + cy3*x84 - x124 - x125 - x18*(-g*x66 - x85 - x86 - x87 + x88 + x89)),
    )


# The hot paths (the plant's integrator, the controller's law) use the forms below: every
# parameter-only product folded into the constants ``k = hoisted_constants(p)``, computed once
# per parameter set, and the rest a polynomial in cos/sin of q2, q3 (the joint angle q1 does not
# enter M, C, G: the arm turns about the vertical). Same values as the functions above to rounding.


def hoisted_constants(p):
    """The parameter-only constants of ``mass_matrix_and_bias_k`` and ``torque_k``
    (a tuple of float, SI units of their terms) from the 35-number vector ``p``."""
    (a1, a2, a3, d1, g, m1, cx1, cy1, cz1, Ixx1, Ixy1, Ixz1, Iyy1, Iyz1, Izz1, m2, cx2, cy2, cz2, Ixx2, Ixy2, Ixz2, Iyy2, Iyz2, Izz2, m3, cx3, cy3, cz3, Ixx3, Ixy3, Ixz3, Iyy3, Iyz3, Izz3) = p
    x0 = a1*m3
    x1 = cx3*x0
    x2 = 2*x1
    x3 = cy2*m2
    x4 = a1*x3
    x5 = 2*x4
    x6 = cy3*x0
    x7 = 2*x6
    x8 = a2*m3
    x9 = cx3*x8
    x10 = 4*x9
    x11 = 2*x9
    x12 = cy3*x8
    x13 = 2*x12
    x14 = g*m3
    x15 = cx3*x14
    x16 = Ixy3 - cx3*cy3*m3
    x17 = -x16
    x18 = Ixz3 - cx3*cz3*m3
    x19 = -x18
    x20 = Iyz3 - cy3*cz3*m3
    x21 = cx2*m2
    x22 = x21 + x8
    x23 = a1*x22
    x24 = -Ixz2 + cz2*x21 + cz3*x8
    x25 = cx3**2*m3
    x26 = cy3**2*m3
    x27 = Izz3 + x25 + x26
    x28 = Ixx3 - Iyy3 - x25 + x26
    x29 = -x28
    x30 = Ixy2 - cx2*cy2*m2 + x16
    x31 = -x30
    x32 = cy2**2*m2
    x33 = a2**2*m3 + cx2**2*m2
    x34 = Iyy2 + Iyy3 + x25 + x33
    x35 = -Ixx2 - Ixx3 - x26 - x32 + x34
    x36 = a1**2
    return (
        -x2,
        -x1,
        x1,
        x2,
        -x5,
        -x4,
        x4,
        x5,
        -x7,
        -x6,
        x6,
        x7,
        -x10,
        -x11,
        -x9,
        x9,
        x11,
        x10,
        -4*x12,
        -x13,
        -x12,
        x12,
        x13,
        -x15,
        x15,
        -g*x3,
        cy3*x14,
        8*x17,
        4*x17,
        2*x17,
        x17,
        x16,
        2*x16,
        4*x16,
        8*x16,
        2*x19,
        x19,
        x18,
        2*x18,
        -Iyz2 + cy2*cz2*m2,
        -x20,
        x20,
        2*x20,
        -x23,
        x23,
        2*x23,
        -g*x22,
        x24,
        -x24,
        x27,
        2*x29,
        x29,
        x28,
        2*x28,
        4*x28,
        4*x31,
        2*x31,
        x31,
        x30,
        2*x30,
        Izz2 + x27 + x32 + x33,
        2*x35,
        x35,
        -x35,
        Iyy1 + cx1**2*m1 + cz1**2*m1 + cz2**2*m2 + cz3**2*m3 + m2*x36 + m3*x36 + x34,
    )


def mass_matrix_and_bias_k(q, qd, k, cos=cos, sin=sin):
    """``mass_matrix_and_bias`` from the constants ``k = hoisted_constants(p)``."""
    qd1, qd2, qd3 = qd
    (k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12, k13, k14, k15, k16, k17, k18, k19, k20, k21, k22, k23, k24, k25, k26, k27, k28, k29, k30, k31, k32, k33, k34, k35, k36, k37, k38, k39, k40, k41, k42, k43, k44, k45, k46, k47, k48, k49, k50, k51, k52, k53, k54, k55, k56, k57, k58, k59, k60, k61, k62, k63, k64,) = k
    C2 = cos(q[1])
    S2 = sin(q[1])
    C3 = cos(q[2])
    S3 = sin(q[2])
    x0 = S3*k13
    x1 = C3*k8 + S3*k0
    x2 = k45 + x1
    x3 = C3*k50 + S3*k33
    x4 = C3*(k22 + x3) + S3*k16 + k63
    x5 = S3*k19
    x6 = C3*k40 + S3*k36
    x7 = C3*k36 + S3*k41
    x8 = k39 + x7
    x9 = qd2*qd3
    x10 = qd3**2
    x11 = C3*k41 + S3*k37
    x12 = qd2**2
    x13 = C3*k34 + S3*k54
    x14 = C3*k54 + S3*k27
    x15 = C3*k0 + S3*k11
    x16 = S3*k22
    x17 = C3*k28 + S3*k50
    x18 = C3*(k13 + x17) + x16
    x19 = k59 + x18
    x20 = C3*k23 + S3*k26
    x21 = C3*k26 + S3*k24
    x22 = S3*k21
    x23 = qd1**2
    x24 = C3*k10 + S3*k2
    x25 = C3*k2 + S3*k9
    x26 = S3*k20
    x27 = C3*(C3*k32 + S3*k52 + k15) + x26
    return (
        ((C2*(C2*x4 + C3*k3 + S2*(C3*(C3*k33 + S3*k53 + k16) + k56 + x5) + S3*k8 + k7) + C3*(C3*k52 + S3*k29 + k19) + S2*x2 + k64 + x0, C2*(k48 + x6) + S2*x8, C2*x6 + S2*x7), (C2*(k48 + x6) + S2*x8, C3*k19 + k60 + x0, C3*k20 + S3*k14 + k49), (C2*x6 + S2*x7, C3*k20 + S3*k14 + k49, k49)),
        (qd1*qd2*(C2*(C2*(C3*(k17 + x13) + S3*k18 + k55) + S2*(C3*(k18 + x14) + S3*k12 + k61) + x2) + S2*(k4 + x15) + x19) + qd1*qd3*(C2*(C2*(C3*(k16 + x13) + k28 + x5) + S2*(C3*(k19 + x14) + k50 + x0) + x1) + S2*x15 + k32 + x18) + x10*(C2*x7 + S2*x11) + x12*(C2*x8 + S2*(k47 + x11)) + x9*(C2*(C3*k35 + S3*k42) + S2*(C3*k42 + S3*k38)), C2*(k25 + x20) + S2*(k46 + x21) + x10*(C3*k14 + x22) + x23*(C2*(C2*x19 + S2*x4 + k43 + x24) + S2*(k6 + x25) + k57 + x27) + x9*(C3*k13 + x16), C2*x20 + S2*x21 + x12*(C3*k15 + x26) + x23*(C2*(C2*(C3*(k14 + x17) + k32 + x22) + S2*(C3*(k21 + x3) + S3*k15 + k52) + x24) + S2*x25 + k30 + x27)),
    )


def torque_k(q, qd, w, a, k, cos=cos, sin=sin):
    """``M(q) a + C(q, qd) w + G(q)`` (N m) from the constants ``k = hoisted_constants(p)``
    (``a`` in rad/s^2, ``w`` in rad/s)."""
    qd1, qd2, qd3 = qd
    w1, w2, w3 = w
    dd1, dd2, dd3 = a
    (k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12, k13, k14, k15, k16, k17, k18, k19, k20, k21, k22, k23, k24, k25, k26, k27, k28, k29, k30, k31, k32, k33, k34, k35, k36, k37, k38, k39, k40, k41, k42, k43, k44, k45, k46, k47, k48, k49, k50, k51, k52, k53, k54, k55, k56, k57, k58, k59, k60, k61, k62, k63, k64,) = k
    C2 = cos(q[1])
    S2 = sin(q[1])
    C3 = cos(q[2])
    S3 = sin(q[2])
    x0 = C3*k40 + S3*k36
    x1 = C3*k36 + S3*k41
    x2 = C2*x0 + S2*x1
    x3 = C3*k41 + S3*k37
    x4 = C2*x1 + S2*x3
    x5 = w3*x4
    x6 = qd3*w2
    x7 = k39 + x1
    x8 = C2*(k48 + x0) + S2*x7
    x9 = qd2*w2
    x10 = S3*k20
    x11 = C3*k33 + S3*k53
    x12 = S3*k14
    x13 = C3*k53 + S3*k28
    x14 = C3*k9 + S3*k1
    x15 = C3*k1 + S3*k10
    x16 = S3*k21
    x17 = C3*(C3*k29 + S3*k51 + k14) + x16
    x18 = C2*(C2*(C3*(k15 + x11) + k29 + x10) + S2*(C3*(k20 + x13) + k51 + x12) + x14) + S2*x15 + k31 + x17
    x19 = S3*k13
    x20 = C3*k50 + S3*k33
    x21 = C3*(k22 + x20) + S3*k16 + k63
    x22 = C3*(k16 + x11) + S3*k19 + k56
    x23 = C2*(C2*x22 + S2*(C3*(k19 + x13) + k62 + x19) + k44 + x14) + S2*(k5 + x15) + k58 + x17
    x24 = C3*k23 + S3*k26
    x25 = C3*k26 + S3*k24
    x26 = C3*k20 + k49 + x12
    x27 = C3*k14 + x16
    x28 = w3*x27
    x29 = C3*k28 + S3*k50
    x30 = C3*k10 + S3*k2
    x31 = C3*k2 + S3*k9
    x32 = C3*(C3*k32 + S3*k52 + k15) + x10
    x33 = qd1*w1
    return (dd1*(C2*(C2*x21 + C3*k3 + S2*x22 + S3*k8 + k7) + C3*(C3*k52 + S3*k29 + k19) + S2*(C3*k8 + S3*k0 + k45) + k64 + x19) + dd2*x8 + dd3*x2 + qd1*w2*x23 + qd1*w3*x18 + qd2*w1*x23 + qd2*x5 + qd3*w1*x18 + qd3*x5 + x4*x6 + x9*(C2*x7 + S2*(k47 + x3)), C2*(k25 + x24) + S2*(k46 + x25) + dd1*x8 + dd2*(C3*k19 + k60 + x19) + dd3*x26 + qd2*x28 + qd3*x28 + x27*x6 + x33*(C2*(C2*(C3*(k13 + x29) + S3*k22 + k59) + S2*x21 + k43 + x30) + S2*(k6 + x31) + k57 + x32), C2*x24 + S2*x25 + dd1*x2 + dd2*x26 + dd3*k49 + x33*(C2*(C2*(C3*(k14 + x29) + k32 + x16) + S2*(C3*(k21 + x20) + S3*k15 + k52) + x30) + S2*x31 + k30 + x32) + x9*(C3*k15 + x10))
