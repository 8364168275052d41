"""Control: the motion generator (reference and its time law), the orbital-stabilising law (5.9)
and the PD baseline, their gain designs (discrete LQR) and the stability of the sampled loop."""
