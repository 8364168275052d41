"""Paths in task space (circles, lines, transition arcs) and their joint paths Φ(s) with Φ′ and Φ″."""
