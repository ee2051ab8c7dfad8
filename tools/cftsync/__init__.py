"""cftsync: the one Python support layer of the repository, imported by tests/python and tools/.

* :mod:`.paths`: the repository root, the FMU folder (``$CFT_FMU_DIR`` resolved once, as the
  Rust side does) and the Rust master binary;
* :mod:`.scenario`: the one reader (and writer) of the scenario files (scenarios/*.toml, the
  format of crates/cft-cosim/src/scenario.rs), with the override names of sweeps;
* :mod:`.fmu`: an unpacked .fmu and the one fmpy instance wrapper (name-based start values,
  ctypes fast paths), and the plant driven on its own;
* :mod:`.master`: an fmpy master of the 2+2 system that makes the Rust master's calls;
* :mod:`.reference`: the plant model written independently in sympy (Appendix A, Table B.1).

Import it as ``tools.cftsync`` from the repository root (pytest puts the root on the path,
tests/python/pytest.ini; tools run as ``python -m tools.<name>``).
"""
