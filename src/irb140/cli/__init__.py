"""Command-line interface: ``irb140 <command>``; each command has its own module."""
