#!/usr/bin/env bash
# The full crash sweep (docs/reliability.md): every rename of the tiny damBreak run as a kill
# point (tests/crash_safety.rs with SPHWATER_KILL_SWEEP=all), then SIGKILLs at random instants
# from outside, each followed by a restart whose outputs must be byte-identical to an
# uninterrupted run. Prints one line per kill. Takes a few minutes on 2 cores.
#   bash tests/faults/kill_sweep.sh [random kills, default 20]
#
# With --non-round: write times that are not round numbers (issue 28, Done means), SIGKILLs at
# random instants in each of eight set-ups (WCSPH and DFSPH; writeControl timeStep with
# writeInterval 7, and runTime with writeInterval 0.0013; compressed binary fields and plain
# ascii), each restarted to the end and compared with that set-up's uninterrupted run: every
# output byte-identical, and one VTU series entry per time folder.
#   bash tests/faults/kill_sweep.sh --non-round [kills per set-up, default 4]
# These sweeps are run by hand (a few minutes on 2 cores), not in CI.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "${1:-}" = "--non-round" ]; then
    exec bash tests/faults/kill_sweep_non_round.sh "${2:-4}"
fi
kills=${1:-20}
echo "== every rename as a kill point"
SPHWATER_KILL_SWEEP=all cargo test --release --locked --test crash_safety \
    a_kill_at_any_rename -- --nocapture 2>&1 | grep -E "kill after|renames|test result"
cargo build --release --locked --bins -q
bin="$PWD/target/release/sph-solve"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
make_case() {
    rm -rf "$1"; mkdir -p "$1"; cp -r cases/damBreak/system cases/damBreak/constant "$1"/
    rm -rf "$1/constant/polyMesh"
    sed -i 's/^\(\s*particleSpacing\s\+\)[^;]*;/\10.02;/' "$1/system/sphDict"
    sed -i 's/^endTime .*/endTime 0.1;/; s/^writeInterval .*/writeInterval 0.004;/; s/^startFrom .*/startFrom latestTime;/' \
        "$1/system/controlDict"
}
# every output but the mesh and the function objects, as "checksum path"
digest() { (cd "$1" && find . -path ./constant -prune -o -path ./postProcessing -prune -o -type f -print \
    | grep -v '^./system' | sort | xargs sha256sum); }
make_case "$work/ref"
"$bin" -q --threads 1 "$work/ref"
digest "$work/ref" > "$work/ref.sum"
make_case "$work/t"
t0=$(date +%s.%N); "$bin" -q --threads 1 "$work/t"; t1=$(date +%s.%N)
wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
echo "== $kills SIGKILLs at random instants of a ${wall} s run"
fail=0
for k in $(seq 1 "$kills"); do
    make_case "$work/run"
    delay=$(awk -v w="$wall" -v s="$RANDOM" 'BEGIN { srand(s); printf "%.3f", rand() * w }')
    "$bin" -q --threads 1 "$work/run" & pid=$!
    sleep "$delay"; kill -KILL "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true
    "$bin" -q --threads 1 "$work/run"
    if diff -q <(digest "$work/run") "$work/ref.sum" >/dev/null; then
        echo "kill $k at ${delay} s: restart identical"
    else
        echo "kill $k at ${delay} s: DIFFERS"; diff <(digest "$work/run") "$work/ref.sum" | head; fail=1
    fi
done
exit $fail
