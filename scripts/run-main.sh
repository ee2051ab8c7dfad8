#!/usr/bin/env bash
# Builds and packages the FMUs (linux64 only: they run here), then runs the co-simulation.
# Needs no Python: `setup.sh --build-only` installs just the Debian packages of the build.
# Safe to run from any folder.
#
# Environment: CFT_FMU_DIR (default <repo>/build/fmus): where the .fmu files are written.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export CFT_FMU_DIR="${CFT_FMU_DIR:-$ROOT/build/fmus}"

bash "$ROOT/scripts/setup.sh" --build-only
cargo run -p fmu-pack --release -- --out "$CFT_FMU_DIR" --platforms linux64

# The main job: scenario (b), section 4.2 of the report, with and without adaptation (the two
# runs go in parallel). Extra arguments go to `cft-cosim run`, e.g. `--duration 300` for a
# shorter run or `--variant adaptive`; another scenario with
# CFT_SCENARIO=scenarios/e-ring-8.toml. Exit codes: `cft-cosim run --help`.
SCENARIO="${CFT_SCENARIO:-$ROOT/scenarios/b-adaptation.toml}"
cargo build --release -q -p cft-cosim
"$ROOT/target/release/cft-cosim" run "$SCENARIO" --fmus "$CFT_FMU_DIR" --out "$ROOT/out" "$@"
