#!/usr/bin/env bash
# Benchmark (not a test): the whole `sph-solve` process on 1 rank x 2 threads against
# `mpirun -np 2 sph-solve -parallel` with 1 thread per rank, in damBreak's developed flow (issue
# 26's target: 2 ranks within 1.25x the wall time of 2 threads). Each solver first runs
# damBreak to t = 0.3 s; then both sides restart from that folder (start-up, reading the
# state, the decomposition and one write included), alternated THREADS RANKS THREADS ... for
# PAIRS pairs (default 3): WCSPH to t = 0.33 s, DFSPH to 0.4 s, adjustable steps (the two sides
# take the same steps: their results are identical). Each pair is preceded by a pair of runs
# with no step (the start-up, mpirun's launch included). Prints the wall time of each run, the
# medians, RANKS/THREADS, and the start-up and per-step parts apart. Needs the MPI build in BIN_DIR (cargo build --release --features mpi).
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
    python3 tests/set_solver.py "$d/system/sphDict" $solver
    end=0.33
    if [ $solver = dfsph ]; then
        end=0.4
    fi
    set_entry "$d/system/controlDict" endTime 0.3
    set_entry "$d/system/controlDict" writeInterval 0.3
    (cd "$d" && RAYON_NUM_THREADS=2 "$bin" -q . >/dev/null)
    set_entry "$d/system/controlDict" startFrom latestTime
    set_entry "$d/system/controlDict" endTime $end
    set_entry "$d/system/controlDict" writeInterval 1
    n=$(head -20 "$d/0.3/lagrangian/water/positions" | grep -E '^[0-9]+$' | head -1)
    declare -a t_thr=() t_rk=() t0_thr=() t0_rk=()
    # each pair: both sides restarted with no step at all (endTime at the start: the start-up,
    # mpirun's launch included), then both to $end
    for ((k = 0; k < 2 * pairs; k++)); do
        for side in threads ranks; do
            r="$work/run"
            rm -rf "$r" && cp -r "$d" "$r"
            [ $((k % 2)) = 0 ] && set_entry "$r/system/controlDict" endTime 0.3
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
            if [ $((k % 2)) = 0 ]; then
                if [ $side = threads ]; then t0_thr+=("$wall"); else t0_rk+=("$wall"); fi
            elif [ $side = threads ]; then t_thr+=("$wall"); else t_rk+=("$wall"); fi
        done
    done
    python3 - "$solver" "${t_thr[*]}" "${t_rk[*]}" "${t0_thr[*]}" "${t0_rk[*]}" "$steps" <<'PY'
import statistics, sys
solver, thr, rk, thr0, rk0 = (sys.argv[1], *(list(map(float, a.split())) for a in sys.argv[2:6]))
steps = int(sys.argv[6])
mt, mr, st, sr = (statistics.median(v) for v in (thr, rk, thr0, rk0))
print(f"{solver}: median 1 rank x 2 threads {mt:.2f} s, 2 ranks x 1 thread {mr:.2f} s: "
      f"ranks/threads = {mr / mt:.3f} (target <= 1.25)")
print(f"{solver}: start-up (no step) {st:.2f} s against {sr:.2f} s; per step "
      f"{1e3 * (mt - st) / steps:.2f} ms against {1e3 * (mr - sr) / steps:.2f} ms: "
      f"ranks/threads = {(mr - sr) / (mt - st):.3f}")
PY
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
