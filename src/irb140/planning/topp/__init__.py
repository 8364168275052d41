"""Time-optimal path parameterisation: the discretised problem and its reachability passes
(:mod:`.reachability`), the optimal profile and the solver over chains of segments
(:mod:`.optimal`), and the dense checks of every limit between gridpoints (:mod:`.limit_ratios`)."""
