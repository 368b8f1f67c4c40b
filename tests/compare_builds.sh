#!/usr/bin/env bash
# Byte-for-byte comparison of two builds on every shipped case: each case (and damBreak once
# more with DFSPH) runs to its first two write times with each build's sph-solve, sph-surface
# meshes the last of them in damBreak and damBreakCylinder, and the time folders, VTU frames,
# postProcessing files and surfaces (VTP, PLY) must be identical.
#
#   bash tests/compare_builds.sh BASE_COMMIT            # builds BASE_COMMIT in a worktree
#   bash tests/compare_builds.sh --bins OLD_DIR NEW_DIR # two folders holding both binaries
#
# With `--vtk-values` first, VTK files (.vtu, .vtp) that differ in bytes are read with pyvista
# (the venv of postprocessing/setup_venv.sh, or $SPHWATER_VENV) and must hold the same points,
# cells and arrays bit for bit: for a change of the VTK writer, where the layout of the XML may
# change but no value may. Every other file must still be byte-identical.
#
# With a commit, the new build is this checkout's target/release (built here first).
# Exits 1 naming the first case whose outputs differ.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

vtk_values=0
if [ "${1:-}" = "--vtk-values" ]; then
    vtk_values=1
    shift
    venv=${SPHWATER_VENV:-$repo/.venv}
    [ -x "$venv/bin/python" ] || { echo "--vtk-values needs the venv ($venv): postprocessing/setup_venv.sh"; exit 1; }
fi

# `same_vtk A B`: the two VTK files hold the same points, cells and arrays, bit for bit
same_vtk() {
    "$venv/bin/python" - "$1" "$2" <<'PY'
import sys
import numpy as np
import pyvista as pv
a, b = (pv.read(p) for p in sys.argv[1:3])
def same(x, y):
    x, y = np.asarray(x), np.asarray(y)
    return x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
ok = same(a.points, b.points) and a.n_cells == b.n_cells
ok = ok and sorted(a.point_data.keys()) == sorted(b.point_data.keys())
ok = ok and all(same(a.point_data[k], b.point_data[k]) for k in a.point_data.keys())
ok = ok and sorted(a.cell_data.keys()) == sorted(b.cell_data.keys())
ok = ok and all(same(a.cell_data[k], b.cell_data[k]) for k in a.cell_data.keys())
if hasattr(a, "faces"):
    ok = ok and same(a.faces, b.faces)
if hasattr(a, "celltypes"):
    ok = ok and same(a.celltypes, b.celltypes)
sys.exit(0 if ok else 1)
PY
}

if [ "${1:-}" = "--bins" ]; then
    old=$(cd "$2" && pwd)
    new=$(cd "$3" && pwd)
else
    base=${1:?usage: compare_builds.sh BASE_COMMIT | --bins OLD_DIR NEW_DIR}
    echo "== building $base in a worktree"
    git worktree add --detach "$work/base" "$base" >/dev/null
    (cd "$work/base" && CARGO_TARGET_DIR="$repo/target/compare-base" \
        cargo build --release --locked --bins -q)
    git worktree remove --force "$work/base"
    old="$repo/target/compare-base/release"
    echo "== building this checkout"
    cargo build --release --locked --bins -q
    new="$repo/target/release"
fi

# `set_entry FILE KEY VALUE`: replace a top-level `KEY value;` line, or append one
set_entry() {
    if grep -qE "^$2[[:space:]]" "$1"; then
        sed -i -E "s|^$2[[:space:]].*|$2 $3;|" "$1"
    else
        echo "$2 $3;" >>"$1"
    fi
}

# the first two write times: endTime = startTime + 2 write intervals
shorten() {
    local cd=$1/system/controlDict
    local start wi wc dt
    start=$(grep -E '^startTime[[:space:]]' "$cd" | awk '{print $2}' | tr -d ';')
    wi=$(grep -E '^writeInterval[[:space:]]' "$cd" | awk '{print $2}' | tr -d ';')
    wc=$(grep -E '^writeControl[[:space:]]' "$cd" | awk '{print $2}' | tr -d ';')
    dt=$(grep -E '^deltaT[[:space:]]' "$cd" | awk '{print $2}' | tr -d ';')
    if [ "$wc" = timeStep ]; then
        set_entry "$cd" endTime "$(python3 -c "print($start + 2 * $wi * $dt)")"
    else
        set_entry "$cd" endTime "$(python3 -c "print($start + 2 * $wi)")"
    fi
}

runs=()
for c in cases/*/; do
    c=${c%/}
    [ -f "$c/system/controlDict" ] && runs+=("$(basename "$c")")
done
runs+=("damBreak:wcsph")

# `vtk_only_values_differ OLD NEW`: the only files that differ are VTK files holding the same
# values; sets nvtk to their number
vtk_only_values_differ() {
    nvtk=0
    local f
    while read -r f; do
        case $f in
            *.vtu | *.vtp) same_vtk "$1/$f" "$2/$f" || { echo "values differ: $f"; return 1; }; nvtk=$((nvtk + 1)) ;;
            *) echo "differs: $f"; return 1 ;;
        esac
    done < <(diff -rq -x log -x '*.log' "$1" "$2" | sed -n -E "s|^Files $1/(.*) and $2/.* differ\$|\1|p")
    # a file only on one side is a difference too
    ! diff -rq -x log -x '*.log' "$1" "$2" | grep -q '^Only in'
}

failed=0
for run in "${runs[@]}"; do
    name=${run%%:*}
    for side in old new; do
        d="$work/$side/$run"
        mkdir -p "$(dirname "$d")"
        cp -r "cases/$name" "$d"
        shorten "$d"
        if [ "$run" = "damBreak:wcsph" ]; then
            python3 tests/set_solver.py "$d/system/sphDict" wcsph
        fi
        bin=$old
        [ $side = new ] && bin=$new
        (cd "$d" && "$bin/sph-solve" -q . >"$work/$side.log" 2>&1) || {
            echo "FAIL $run: sph-solve ($side) failed:"; cat "$work/$side.log"; failed=1; }
        if [ "$run" = damBreak ] || [ "$run" = damBreakCylinder ]; then
            (cd "$d" && "$bin/sph-surface" -q -latestTime . >"$work/$side.log" 2>&1) || {
                echo "FAIL $run: sph-surface ($side) failed:"; cat "$work/$side.log"; failed=1; }
        fi
    done
    # the log of a run (timings, host) may differ; the files may not
    if diff -r -x log -x '*.log' "$work/old/$run" "$work/new/$run" >"$work/diff.txt"; then
        n=$(find "$work/new/$run" -type f | wc -l)
        echo "same $run ($n files)"
    elif [ $vtk_values = 1 ] && vtk_only_values_differ "$work/old/$run" "$work/new/$run"; then
        n=$(find "$work/new/$run" -type f | wc -l)
        echo "same $run ($n files; $nvtk VTK files equal in values, not in bytes)"
    else
        echo "DIFFERENT $run:"; head -20 "$work/diff.txt"; failed=1
    fi
done
[ $failed = 0 ] && echo "all ${#runs[@]} runs identical$([ $vtk_values = 1 ] && echo " (VTK files in values)" || echo " byte for byte")" || { echo "outputs differ"; exit 1; }
