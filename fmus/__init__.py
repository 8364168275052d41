"""The co-simulation units (FMI 2.0, pythonfmu) and their build.

Each unit is a thin adapter over the domain library :mod:`irb140`:

* ``plant/irb140_plant_unit.py``: the arm, M q'' + C q' + G + F(q') = tau;
* ``trajectory/irb140_trajectory_unit.py``: motion generator and trajectory blocks;
* ``controller/irb140_orbital_controller_unit.py``: the orbital-stabilising law (5.9);
* ``controller/irb140_pd_controller_unit.py``: PD with gravity compensation (Section 2.4);
* ``sensor/irb140_sensor_unit.py``: encoders (quantisation, noise, differenced velocity, delay).

:mod:`irb140_fmus.build` packs them into ``.fmu`` files.
"""
