"""The repository's Python tools: `cftsync` (the support package that tests/python and every
tool import), `tuning` (sweeps and gain tuning on Dask, the SSP archive), `systems` (the
generator of systems/) and single-purpose scripts, each run from the repository root as
`python -m tools.<name>`."""
