"""Simulation: the plant (stick–slip friction, joint stops, payload), the sensor, and what a run's
recording says (periods, tracking errors, deviation, statuses)."""
