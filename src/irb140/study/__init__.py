"""Studies: many closed-loop cases of one scenario, run as Dask tasks.

* :mod:`.grid` — sweep parameters (``KEY=V1,V2``) into the scenario, checked before anything runs;
* :mod:`.uncertainty` — the plant's uncertainties and their seeded Monte Carlo samples;
* :mod:`.store` — results appended as each case finishes, read back to resume;
* :mod:`.statistics` — success rate, percentiles, worst samples;
* :mod:`.runner` — the cases on a ``dask.distributed`` cluster (local or remote), keeping every
  finished result through Ctrl-C and lost workers.

The modules but :mod:`.runner` are numpy-only; the runner imports Dask when it runs.
"""
