"""Where things are: the repository root, the FMU folder and the Rust master binary.

``$CFT_FMU_DIR`` is resolved the way the Rust side resolves it (crates/cft-cosim and the
Rust tests): a relative path is taken from the repository root, and the default is
``<root>/build/fmus``. ``$CFT_COSIM`` names the master binary; else it is
``<$CARGO_TARGET_DIR or <root>/target>/release/cft-cosim`` (a relative $CARGO_TARGET_DIR from
the root).
"""

from __future__ import annotations

import os
import pathlib
import subprocess

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"
FMU_FILES = {"plant": "cft_plant.fmu", "controller": "cft_controller.fmu"}


def from_root(given: str | os.PathLike) -> pathlib.Path:
    """`given`, taken relative to the repository root unless it is absolute."""
    path = pathlib.Path(given)
    return path if path.is_absolute() else REPO / path


def fmu_dir() -> pathlib.Path:
    """$CFT_FMU_DIR (relative to the repository root if relative), default <root>/build/fmus."""
    given = os.environ.get("CFT_FMU_DIR")
    return from_root(given) if given else REPO / "build" / "fmus"


def missing_fmu_message(path: pathlib.Path) -> str:
    return f"{path} not found: build the FMUs first (cargo run -p fmu-pack --release -- --out {path.parent})"


def cosim_binary() -> pathlib.Path:
    """$CFT_COSIM, else <$CARGO_TARGET_DIR or <root>/target>/release/cft-cosim."""
    if "CFT_COSIM" in os.environ:
        return pathlib.Path(os.environ["CFT_COSIM"])
    return from_root(os.environ.get("CARGO_TARGET_DIR", REPO / "target")) / "release" / "cft-cosim"


def ensure_cosim() -> pathlib.Path:
    """cosim_binary(), built with `cargo build --release -p cft-cosim` if it is missing."""
    exe = cosim_binary()
    if not exe.is_file():
        build = subprocess.run(["cargo", "build", "--release", "-q", "-p", "cft-cosim"], cwd=REPO,
                               capture_output=True, text=True)
        if build.returncode != 0 or not exe.is_file():
            raise FileNotFoundError(f"{exe}: not there after cargo build:\n{build.stderr[-3000:]}")
    return exe
