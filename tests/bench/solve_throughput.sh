#!/usr/bin/env bash
# Benchmark (not a test): the whole sph-solve process of two builds in damBreak's developed
# flow, side by side. Each solver (WCSPH, DFSPH) first runs damBreak to t = 0.3 s with the new
# build; then each build restarts from that folder for 1 000 fixed steps of 5e-5 s (start-up,
# reading the state, boundary sampling and one write included), alternated OLD NEW OLD NEW ...
# for PAIRS pairs (default 3). Prints particle-steps/s per run, the medians and NEW/OLD.
#
#   bash tests/bench/solve_throughput.sh OLD_BIN_DIR NEW_BIN_DIR [PAIRS]
set -euo pipefail
cd "$(dirname "$0")/../.."
old=$(cd "$1" && pwd)
new=$(cd "$2" && pwd)
pairs=${3:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

set_entry() { sed -i -E "s|^$2[[:space:]].*|$2 $3;|" "$1"; }

echo "host: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
for solver in wcsph dfsph; do
    d="$work/$solver"
    cp -r cases/damBreak "$d"
    python3 tests/set_solver.py "$d/system/sphDict" $solver
    set_entry "$d/system/controlDict" endTime 0.3
    set_entry "$d/system/controlDict" writeInterval 0.3
    (cd "$d" && "$new/sph-solve" -q . >/dev/null)
    set_entry "$d/system/controlDict" startFrom latestTime
    set_entry "$d/system/controlDict" endTime 0.35
    set_entry "$d/system/controlDict" writeInterval 0.05
    set_entry "$d/system/controlDict" deltaT 5e-5
    set_entry "$d/system/controlDict" adjustTimeStep no
    n=$(head -20 "$d/0.3/lagrangian/water/positions" | grep -E '^[0-9]+$' | head -1)
    declare -a t_old=() t_new=()
    for ((k = 0; k < pairs; k++)); do
        for side in old new; do
            r="$work/run"
            rm -rf "$r" && cp -r "$d" "$r"
            bin=$old
            [ $side = new ] && bin=$new
            s=$(date +%s.%N)
            (cd "$r" && "$bin/sph-solve" -q . >/dev/null)
            e=$(date +%s.%N)
            rate=$(python3 -c "print(f'{$n * 1000 / ($e - $s):.4g}')")
            echo "$solver $side: $(python3 -c "print(f'{$e - $s:.2f}')") s, $rate particle-steps/s"
            if [ $side = old ]; then t_old+=("$rate"); else t_new+=("$rate"); fi
        done
    done
    python3 - "$solver" "$n" "${t_old[*]}" "${t_new[*]}" <<'EOF'
import statistics, sys
solver, n, old, new = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(), sys.argv[4].split()
mo, mn = statistics.median(map(float, old)), statistics.median(map(float, new))
print(f"{solver}: {n} particles, median old {mo:.4g}, new {mn:.4g} particle-steps/s: new/old = {mn / mo:.3f}")
EOF
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
