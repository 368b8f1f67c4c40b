#!/usr/bin/env bash
# Benchmark (not a test): the user's main job, `sph-solve cases/damBreak` to its endTime (1 s,
# 51 time folders and VTK frames, probes), as shipped (DFSPH) and with WCSPH's own settings
# (tests/set_solver.py), alternated DFSPH WCSPH DFSPH ... for PAIRS pairs (default 2). Prints
# each run's wall time, steps and backstop catches, the medians and DFSPH/WCSPH.
#
#   bash tests/bench/dambreak_solvers.sh BIN_DIR [PAIRS]
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=$(cd "$1" && pwd)/sph-solve
pairs=${2:-2}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "host: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
declare -A times=([dfsph]="" [wcsph]="")
for ((k = 0; k < pairs; k++)); do
    for solver in dfsph wcsph; do
        r="$work/run"
        rm -rf "$r" && cp -r cases/damBreak "$r"
        [ $solver = wcsph ] && python3 tests/set_solver.py "$r/system/sphDict" wcsph
        s=$(date +%s.%N)
        "$bin" "$r" >"$work/log" 2>/dev/null
        e=$(date +%s.%N)
        wall=$(python3 -c "print(f'{$e - $s:.1f}')")
        steps=$(awk '$1 == "steps" { print $2 }' "$work/log")
        caught=$(grep 'wall crossings caught' "$work/log" | awk '{ print $4 }')
        echo "$solver: $wall s, $steps steps, $caught wall crossings caught, load $(cut -d' ' -f1 /proc/loadavg)"
        times[$solver]+=" $wall"
    done
done
python3 - "${times[dfsph]}" "${times[wcsph]}" <<'EOF'
import statistics, sys
d, w = (statistics.median(map(float, a.split())) for a in sys.argv[1:3])
print(f"median DFSPH {d:.1f} s, WCSPH {w:.1f} s: DFSPH/WCSPH = {d / w:.3f}")
EOF
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
