"""Run a tsfmu sweep on a Dask cluster: the scenarios of `tsfmu sweep SPEC --plan-only`, in chunks,
on workers that drive the FMUs with fmpy's FMU2Slave in the call sequence of tsfmu's built-in
master; the table is the one `tsfmu sweep` writes, row for row (docs/sweeps.md, "Dask")."""

from .sweep import run_sweep  # noqa: F401
