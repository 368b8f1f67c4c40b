#!/usr/bin/env bash
# Benchmark (not a test): the whole `sph-solve` process on 1 rank x 2 threads against
# `mpirun -np 2 sph-solve -parallel` with 1 thread per rank, in damBreak's developed flow (issue
# 26's target: 2 ranks within 1.25x the wall time of 2 threads). Each solver first runs
# damBreak to t = 0.3 s; then both sides restart from that folder (start-up, reading the
# state, the decomposition and one write included), alternated THREADS RANKS THREADS ... for
# PAIRS pairs (default 3): WCSPH to t = 0.33 s, DFSPH to 0.4 s, adjustable steps (the two sides
# take the same steps: their results are identical). Prints the wall time of each run, the
# medians and RANKS/THREADS. Needs the MPI build in BIN_DIR (cargo build --release --features mpi).
#
#   bash tests/bench/parallel_throughput.sh BIN_DIR [PAIRS]
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=$(cd "$1" && pwd)/sph-solve
pairs=${2:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
root=()
[ "$(id -u)" = 0 ] && root=(--allow-run-as-root)
set_entry() { sed -i -E "s|^$2[[:space:]].*|$2 $3;|" "$1"; }

echo "host: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
for solver in wcsph dfsph; do
    d="$work/$solver"
    cp -r cases/damBreak "$d"
    end=0.33
    if [ $solver = dfsph ]; then
        sed -i -E 's|type[[:space:]]+wcsph;|type dfsph;|; s|type[[:space:]]+fourtakas2019;|type none;|' "$d/system/sphDict"
        end=0.4
    fi
    set_entry "$d/system/controlDict" endTime 0.3
    set_entry "$d/system/controlDict" writeInterval 0.3
    (cd "$d" && RAYON_NUM_THREADS=2 "$bin" -q . >/dev/null)
    set_entry "$d/system/controlDict" startFrom latestTime
    set_entry "$d/system/controlDict" endTime $end
    set_entry "$d/system/controlDict" writeInterval 1
    n=$(head -20 "$d/0.3/lagrangian/water/positions" | grep -E '^[0-9]+$' | head -1)
    declare -a t_thr=() t_rk=()
    for ((k = 0; k < pairs; k++)); do
        for side in threads ranks; do
            r="$work/run"
            rm -rf "$r" && cp -r "$d" "$r"
            s=$(date +%s.%N)
            if [ $side = threads ]; then
                (cd "$r" && RAYON_NUM_THREADS=2 "$bin" . > "$work/log")
            else
                (cd "$r" && mpirun "${root[@]}" --oversubscribe -np 2 -x RAYON_NUM_THREADS=1 "$bin" -parallel . > "$work/log")
            fi
            e=$(date +%s.%N)
            steps=$(grep -E '^  steps' "$work/log" | awk '{print $2}')
            wall=$(python3 -c "print(f'{$e - $s:.2f}')")
            echo "$solver $side: $wall s for $steps steps of $n particles"
            if [ $side = threads ]; then t_thr+=("$wall"); else t_rk+=("$wall"); fi
        done
    done
    python3 - "$solver" "${t_thr[*]}" "${t_rk[*]}" <<'PY'
import statistics, sys
solver, thr, rk = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
mt, mr = statistics.median(map(float, thr)), statistics.median(map(float, rk))
print(f"{solver}: median 1 rank x 2 threads {mt:.2f} s, 2 ranks x 1 thread {mr:.2f} s: ranks/threads = {mr / mt:.3f} (target <= 1.25)")
PY
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
