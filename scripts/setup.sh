#!/usr/bin/env bash
# Installs what the build and the tests need, idempotently; safe to run from any folder.
#
#   - Debian packages: libclang-dev (bindgen in the fmi-sys crate), pkg-config, binutils (nm,
#     used by the Python tests), libtbb12 (the ecos co-simulation library of PyPI's ecospy,
#     used by the Python tests), no font (the master's plots carry their own), llvm (llvm-nm, llvm-objdump: read the win64 and darwin64 binaries),
#     wine64 (runs the win64 binaries in crates/fmu-pack/tests/wine.rs; wine64 alone needs no
#     X server for console programs), qemu-user and libc6-arm64-cross (qemu-aarch64 and the
#     aarch64 glibc it runs the aarch64 master and FMUs with, crates/cft-cosim/tests/aarch64.rs);
#     `apt-get update` runs only when something is missing.
#   - the Rust targets fmu-pack builds for (rustup target add, only those missing):
#     x86_64-unknown-linux-gnu, x86_64-pc-windows-gnu, x86_64-apple-darwin, aarch64-apple-darwin,
#     aarch64-unknown-linux-gnu.
#   - <repo>/.venv with tests/python/requirements.txt and scripts/cross-requirements.txt
#     (cargo-zigbuild and ziglang, pinned: fmu-pack's cross builds), reinstalled only when one
#     of those files (or the interpreter) changed: a stamp with their hash is kept inside .venv.
#
# Environment: PYTHON (default: python3.11 if present, else python3).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
REQUIREMENTS="$ROOT/tests/python/requirements.txt"
CROSS_REQUIREMENTS="$ROOT/scripts/cross-requirements.txt"
RUST_TARGETS=(x86_64-unknown-linux-gnu x86_64-pc-windows-gnu x86_64-apple-darwin aarch64-apple-darwin
    aarch64-unknown-linux-gnu)
STAMP="$VENV/.requirements.sha256"

log() { printf 'setup: %s\n' "$*" >&2; }

# ---------------------------------------------------------------- Debian packages
APT_PACKAGES=(libclang-dev binutils pkg-config libtbb12 llvm wine64 qemu-user libc6-arm64-cross)

# `setup.sh --build-only` (scripts/run-main.sh): only the Debian packages that building the
# FMUs and the master needs (python3-venv for fmu-pack's cross-build tools); no test venv.
BUILD_ONLY=0
if [[ "${1:-}" == "--build-only" ]]; then
    BUILD_ONLY=1
    APT_PACKAGES=(libclang-dev binutils pkg-config python3-venv)
fi
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
    if [[ "$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)" != "install ok installed" ]]; then
        missing+=("$pkg")
    fi
done

if ((BUILD_ONLY == 0)); then
if [[ -z "${PYTHON:-}" ]]; then
    if command -v python3.11 >/dev/null 2>&1; then PYTHON=python3.11; else PYTHON=python3; fi
fi
command -v "$PYTHON" >/dev/null 2>&1 || { log "error: $PYTHON not found"; exit 1; }
# Debian splits venv/ensurepip into python3-venv.
if ! "$PYTHON" -c 'import ensurepip, venv' >/dev/null 2>&1; then
    missing+=(python3-venv)
fi
fi

if ((${#missing[@]})); then
    SUDO=()
    if [[ $(id -u) -ne 0 ]]; then
        command -v sudo >/dev/null 2>&1 || { log "error: need root (or sudo) to install ${missing[*]}"; exit 1; }
        SUDO=(sudo)
    fi
    log "installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    "${SUDO[@]}" apt-get update -q
    "${SUDO[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

((BUILD_ONLY)) && exit 0

# ---------------------------------------------------------------- Rust components
# rustfmt and clippy: the fmt and clippy gates of scripts/test.sh (a no-op when present).
if command -v rustup >/dev/null 2>&1; then rustup component add rustfmt clippy >/dev/null 2>&1 || log "warning: rustup could not add rustfmt/clippy"; fi

# ---------------------------------------------------------------- Rust targets
if command -v rustup >/dev/null 2>&1; then
    installed="$(rustup target list --installed)"
    wanted=()
    for t in "${RUST_TARGETS[@]}"; do
        grep -qx "$t" <<<"$installed" || wanted+=("$t")
    done
    if ((${#wanted[@]})); then
        log "rustup target add ${wanted[*]}"
        rustup target add "${wanted[@]}"
    fi
else
    log "warning: rustup not found; fmu-pack needs the Rust targets ${RUST_TARGETS[*]}"
fi

# ---------------------------------------------------------------- Python venv
if [[ ! -x "$VENV/bin/python" ]] || ! "$VENV/bin/python" -c 'import sys' >/dev/null 2>&1; then
    log "creating $VENV with $PYTHON"
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV"
fi

want="$( { sha256sum "$REQUIREMENTS" "$CROSS_REQUIREMENTS" | cut -d' ' -f1; "$VENV/bin/python" -c 'import sys; print(sys.version)'; } | sha256sum | cut -d' ' -f1)"
have="$(cat "$STAMP" 2>/dev/null || true)"
if [[ "$want" != "$have" ]]; then
    log "installing tests/python/requirements.txt and scripts/cross-requirements.txt into .venv"
    "$VENV/bin/python" -m pip install --disable-pip-version-check --no-input -q \
        -r "$REQUIREMENTS" -r "$CROSS_REQUIREMENTS"
    printf '%s\n' "$want" >"$STAMP"
else
    log ".venv is up to date"
fi
