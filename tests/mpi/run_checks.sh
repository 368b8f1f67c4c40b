#!/usr/bin/env bash
# The decomposed step over Open MPI (issue 26): damBreak at 10 mm on 1-4 ranks, WCSPH for 200
# steps and DFSPH for 60, every owned particle compared bit for bit with the serial run that
# each rank also steps (tests/mpi/mpi_step_check.rs). Needs the example built with the `mpi`
# feature: cargo build --release --features mpi --example mpi_step_check
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="$PWD/target/release/examples/mpi_step_check"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
root=()
[ "$(id -u)" = 0 ] && root=(--allow-run-as-root)
for solver in wcsph dfsph; do
    case="$tmp/$solver"
    cp -r cases/damBreak "$case"
    sed -i 's/^particleSpacing .*/particleSpacing 0.01;/' "$case/system/sphDict"
    python3 tests/set_solver.py "$case/system/sphDict" "$solver"
    grep -q "type *$solver;" "$case/system/sphDict"
    steps=200
    [ "$solver" = dfsph ] && steps=60
    for n in 1 2 3 4; do
        echo -n "$solver: "
        mpirun "${root[@]}" --oversubscribe -np "$n" -x RAYON_NUM_THREADS=1 \
            "$bin" check "$case" "$steps"
    done
done
