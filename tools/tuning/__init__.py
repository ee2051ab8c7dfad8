"""Gain tuning at scale for the two-robot CFT co-simulation.

`python -m tools.tuning sweep --grid grid.toml --out results.csv` evaluates a grid of gains,
k and laws; `python -m tools.tuning tune --spec tune.toml --out results.csv` searches gains
automatically; both run one Rust-master co-simulation per Dask task (tools.tuning.runner).
`python -m tools.tuning plot` draws the stability map and error-against-gains figures;
`python -m tools.tuning ssp` builds the SSP 1.0 archive of the whole system
(tools.tuning.ssp). See docs/tuning.md.
"""
