#!/usr/bin/env bash
# Builds and packages the FMUs, then runs the co-simulation. Safe to run from any folder.
#
# Environment: CFT_FMU_DIR (default <repo>/build/fmus): where the .fmu files are written.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export CFT_FMU_DIR="${CFT_FMU_DIR:-$ROOT/build/fmus}"

bash "$ROOT/scripts/setup.sh"
cargo run -p fmu-pack --release -- --out "$CFT_FMU_DIR"

# TODO(lead): run the co-simulation master on "$CFT_FMU_DIR"/*.fmu here.
echo "run-main.sh: the FMUs are in $CFT_FMU_DIR; the co-simulation master is not wired in yet (TODO)."
