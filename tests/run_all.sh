#!/usr/bin/env bash
# Every test of the project: formatting and lints (rustfmt, clippy with warnings as errors), the
# Rust suite (unit, integration, validation, case smoke tests), the decomposed step on 1-4 Open
# MPI ranks, and the Python post-processing suite against freshly built binaries. Installs what
# it needs: Open MPI from Debian's packages (as root), the sphpost package into .venv (editable,
# every version pinned by constraints.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== cargo fmt --check, cargo clippy -D warnings"
if cargo fmt --version >/dev/null 2>&1 && cargo clippy --version >/dev/null 2>&1; then
    cargo fmt --check
    cargo clippy --release --locked --all-targets -q -- -D warnings
else
    echo "warning: rustfmt or clippy missing from this toolchain (rustup component add rustfmt clippy); skipped" >&2
fi
echo "== Open MPI for the decomposed step (cargo feature mpi)"
if ! command -v mpirun >/dev/null || ! command -v mpicc >/dev/null || ! ldconfig -p 2>/dev/null | grep -q 'libclang'; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        apt-get update -qq && apt-get install -y -qq libopenmpi-dev openmpi-bin libclang-dev >/dev/null \
            || echo "warning: apt-get could not install Open MPI" >&2
    fi
fi
# one build for everything: the feature only adds the MPI transport and its check
features=()
if command -v mpirun >/dev/null && command -v mpicc >/dev/null && ldconfig -p 2>/dev/null | grep -q 'libclang'; then
    features=(--features mpi)
else
    echo "warning: Open MPI or libclang missing (apt-get install libopenmpi-dev openmpi-bin libclang-dev); the MPI checks are skipped" >&2
fi
echo "== cargo build --release"
cargo build --release --locked "${features[@]}" --bins --examples
echo "== cargo test --release"
cargo test --release --locked "${features[@]}"
if [ ${#features[@]} -gt 0 ]; then
    echo "== MPI: the decomposed step on 1-4 Open MPI ranks"
    bash tests/mpi/run_checks.sh
    echo "== MPI: mpirun -np N sph-solve -parallel against the serial run, file for file"
    bash tests/mpi/solve_checks.sh
fi
echo "== python venv (.venv: sphpost[test], postprocessing/constraints.txt)"
# off-screen rendering needs Mesa's EGL/GL libraries (present on the standard image)
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        apt-get update -qq && apt-get install -y -qq libegl1 libgl1 libgl1-mesa-dri >/dev/null
    else
        echo "warning: libEGL.so.1 not found; install Mesa (libegl1 libgl1 libgl1-mesa-dri) for the render tests" >&2
    fi
fi
bash postprocessing/setup_venv.sh .venv
echo "== pytest postprocessing"
SPHWATER_BIN="$PWD/target/release" .venv/bin/python -m pytest postprocessing -q -p no:cacheprovider
