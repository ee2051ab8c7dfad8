#!/usr/bin/env bash
# The whole test suite: setup, the fmt, clippy and doc gates, build + package the FMUs, the Rust
# tests, the Python tests.
# Runs every step even after a failure (so each prints its summary) and exits non-zero if
# any failed; on success the last line is pytest's summary. Safe to run from any folder.
#
# Environment: CFT_FMU_DIR (default <repo>/build/fmus): where the .fmu files go and where
# the tests read them.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export CFT_FMU_DIR="${CFT_FMU_DIR:-$ROOT/build/fmus}"

failed=()
step() {
    local name="$1"
    shift
    local start=$SECONDS
    printf '\n==> %s\n' "$name"
    if "$@"; then
        printf '==> %s: ok (%ds)\n' "$name" $((SECONDS - start))
    else
        printf '==> %s: FAILED (%ds)\n' "$name" $((SECONDS - start))
        failed+=("$name")
    fi
}

step "setup" bash "$ROOT/scripts/setup.sh"
# The gates: formatting (rustfmt.toml) and clippy with every warning an error, on every
# target of the workspace (a check build in the dev profile, about 1-2 minutes).
step "cargo fmt --check" cargo fmt --all --check
step "cargo clippy" cargo clippy --workspace --all-targets --quiet -- -D warnings
# The API documentation builds without a warning (broken or private intra-doc links, stray
# HTML in doc comments).
step "cargo doc" env RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
# Release everywhere: the FMUs need the release build anyway, and the tests then reuse it.
step "fmu-pack" cargo run -p fmu-pack --release -- --out "$CFT_FMU_DIR"
step "cargo test" cargo test --workspace --release
# pytest runs last and prints nothing after its own summary line on success, so that line
# closes the output.
printf '\n==> pytest\n'
if ! "$ROOT/.venv/bin/python" -m pytest "$ROOT/tests/python" -q; then
    failed+=("pytest")
fi

if ((${#failed[@]})); then
    printf '\ntest.sh: FAILED: %s\n' "${failed[*]}" >&2
    exit 1
fi
