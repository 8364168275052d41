"""The robot: the thesis's IRB140 parameters (Tables 4.1–4.2), kinematics (FK, IK, Jacobian) and
dynamics (M, C, G, friction) from a recursive Newton–Euler algorithm and the code generated from it."""
