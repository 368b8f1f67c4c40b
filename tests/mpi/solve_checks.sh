#!/usr/bin/env bash
# `mpirun -np N sph-solve -parallel` (issue 26): damBreak at 10 mm to t = 0.03 s on 1-3 Open MPI
# ranks writes the serial run's time folders, VTU frames, series indices and probe files byte
# for byte (`diff -r`), with WCSPH and DFSPH; so does damBreakFloatingBox (a floating body, its
# loads and motion record); a run stopped at a write time on 3 ranks and restarted on 2 ends as
# the serial run. Needs the MPI build of the solver:
# cargo build --release --features mpi --bin sph-solve
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="$PWD/target/release/sph-solve"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
root=()
[ "$(id -u)" = 0 ] && root=(--allow-run-as-root)
run() { mpirun "${root[@]}" --oversubscribe -np "$1" -x RAYON_NUM_THREADS=1 "$bin" -parallel -q "$2"; }
outputs() { (cd "$1" && find . -path ./system -prune -o -path ./constant -prune -o -type f -print | sort); }
# CASE copied to $tmp/NAME at SPACING with SOLVER, to t = 0.03 s written every 0.01 s; run
# serially (2 threads) and on each rank count of the rest, every output compared with diff -r
check_ranks() {
    local case=$1 name=$2 spacing=$3 solver=$4 base="$tmp/$2"
    shift 4
    cp -r "cases/$case" "$base"
    "$base/Allclean"  # a shipped case the user has run holds time folders of its own settings
    sed -i "s/^particleSpacing .*/particleSpacing $spacing;/" "$base/system/sphDict"
    python3 tests/set_solver.py "$base/system/sphDict" "$solver"
    sed -i 's/^endTime .*/endTime 0.03;/; s/^writeInterval .*/writeInterval 0.01;/' "$base/system/controlDict"
    grep -q "type *$solver;" "$base/system/sphDict"
    cp -r "$base" "$base.serial"
    RAYON_NUM_THREADS=2 "$bin" -q "$base.serial"
    for n in "$@"; do
        cp -r "$base" "$base.$n"
        run "$n" "$base.$n"
        if ! diff -r -q -x system -x constant "$base.serial" "$base.$n"; then
            echo "$name: $n ranks: outputs differ from the serial run" >&2
            exit 1
        fi
        echo "$name: $n ranks: $(outputs "$base.$n" | wc -l) files, identical to the serial run"
    done
}
for solver in wcsph dfsph; do
    check_ranks damBreak "$solver" 0.01 "$solver" 1 2 3
done
# a floating body (its loads summed over the ranks in MPI_Allreduce), its `forces`, `motion.dat`
# and state in every time folder
check_ranks damBreakFloatingBox floating 0.008 dfsph 2 3
# stopped at t = 0.02 on 3 ranks, restarted on 2
case="$tmp/restart"
cp -r "$tmp/wcsph" "$case"
sed -i 's/^endTime .*/endTime 0.02;/' "$case/system/controlDict"
run 3 "$case"
sed -i 's/^endTime .*/endTime 0.03;/; s/^startFrom .*/startFrom latestTime;/' "$case/system/controlDict"
run 2 "$case"
diff -r -q -x system -x constant -x postProcessing "$tmp/wcsph.serial" "$case"
echo "restart: 3 ranks to 0.02 s, 2 ranks to 0.03 s: identical to the serial run"
# the case's Allrun-parallel: the solver on 2 ranks, then the surfaces
case="$tmp/allrun"
cp -r cases/damBreak "$case"
"$case/Allclean"
cp "$tmp/wcsph/system/sphDict" "$tmp/wcsph/system/controlDict" "$case/system/"
SPHWATER_BIN="$PWD/target/release" NP=2 "$case/Allrun-parallel" -q > /dev/null
for t in 0 0.01 0.02 0.03; do diff -r -q "$tmp/wcsph.serial/$t" "$case/$t"; done
ls "$case"/VTK/surface_*.vtp > /dev/null
echo "Allrun-parallel: the time folders of the serial run, and $(ls "$case"/VTK/surface_*.vtp | wc -l) surfaces"
