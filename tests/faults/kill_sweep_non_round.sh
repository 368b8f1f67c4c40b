#!/usr/bin/env bash
# The kill sweep at non-round write times (`tests/faults/kill_sweep.sh --non-round`): for each
# of eight set-ups of the tiny damBreak (Δx = 2 cm, endTime 0.05 s) — pressureSolver wcsph or
# dfsph; writeControl timeStep with writeInterval 7, or runTime with writeInterval 0.0013;
# writeFormat binary with writeCompression on, or ascii without — one uninterrupted run, then
# KILLS SIGKILLs at random instants, each followed by restarts (startFrom latestTime) to the
# end. After each: every output file byte-identical to the uninterrupted run's, and the VTU
# series holding one entry per complete time folder. Prints one line per kill.
#   bash tests/faults/kill_sweep_non_round.sh [kills per set-up, default 4]
set -euo pipefail
cd "$(dirname "$0")/../.."
kills=${1:-4}
cargo build --release --locked --bins -q
bin="$PWD/target/release/sph-solve"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# `set_entry FILE KEY VALUE`: replace a top-level `KEY ...;` line or `KEY { ... }` block
set_entry() {
    python3 - "$1" "$2" "$3" <<'PY'
import re, sys
path, key, value = sys.argv[1:]
text = open(path).read()
pat = re.compile(r'^' + re.escape(key) + r'\b(?:[^;{\n]*;|\s*\{[^}]*\})', re.M)
text, n = pat.subn(lambda m: f'{key} {value};', text, count=1)
if n == 0:
    text += f'\n{key} {value};\n'
open(path, 'w').write(text)
PY
}
make_case() { # DIR SOLVER CONTROL INTERVAL FORMAT COMPRESSION
    rm -rf "$1"; mkdir -p "$1"; cp -r cases/damBreak/system cases/damBreak/constant "$1"/
    rm -rf "$1/constant/polyMesh"
    set_entry "$1/system/sphDict" particleSpacing 0.02
    python3 tests/set_solver.py "$1/system/sphDict" "$2"
    local cd="$1/system/controlDict"
    set_entry "$cd" endTime 0.05
    set_entry "$cd" startFrom latestTime
    set_entry "$cd" writeControl "$3"
    set_entry "$cd" writeInterval "$4"
    set_entry "$cd" writeFormat "$5"
    set_entry "$cd" writeCompression "$6"
}
digest() { (cd "$1" && find . -path ./constant -prune -o -path ./postProcessing -prune -o -type f -print \
    | grep -v '^./system' | sort | xargs sha256sum); }
# complete time folders (those with uniform/time) and the series' entries
folders() { (cd "$1" && for d in */uniform/time; do [ -e "$d" ] && echo "${d%%/*}"; done | wc -l); }
entries() { grep -c '"name"' "$1/VTK/particles.vtu.series"; }
fail=0; total=0
for solver in wcsph dfsph; do
  for control in "timeStep 7" "runTime 0.0013"; do
    for fmt in "binary on" "ascii off"; do
      set -- $control; wc_="$1"; wi="$2"; set -- $fmt; wf="$1"; comp="$2"
      label="$solver $wc_ $wi $wf compression $comp"
      make_case "$work/ref" "$solver" "$wc_" "$wi" "$wf" "$comp"
      t0=$(date +%s.%N); "$bin" -q --threads 1 "$work/ref"; t1=$(date +%s.%N)
      wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
      digest "$work/ref" > "$work/ref.sum"
      echo "== $label: ${wall} s, $(folders "$work/ref") time folders, $(entries "$work/ref") series entries"
      [ "$(folders "$work/ref")" = "$(entries "$work/ref")" ] || { echo "uninterrupted run: series != folders"; fail=1; }
      for k in $(seq 1 "$kills"); do
          make_case "$work/run" "$solver" "$wc_" "$wi" "$wf" "$comp"
          delay=$(awk -v w="$wall" -v s="$RANDOM" 'BEGIN { srand(s); printf "%.3f", 0.05 + rand() * (w - 0.05) }')
          "$bin" -q --threads 1 "$work/run" & pid=$!
          sleep "$delay"; kill -KILL "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true
          at=$({ ls "$work/run" | grep -E '^[0-9.e-]+$' || true; } | sort -g | tail -1)
          total=$((total + 1))
          if ! "$bin" -q --threads 1 "$work/run" 2>"$work/err"; then
              echo "kill $k at ${delay} s (last folder ${at:-none}): RESTART FAILED: $(cat "$work/err")"
              fail=1; continue
          fi
          f=$(folders "$work/run"); e=$(entries "$work/run")
          if diff -q <(digest "$work/run") "$work/ref.sum" >/dev/null && [ "$f" = "$e" ]; then
              echo "kill $k at ${delay} s (last folder ${at:-none}): restart identical, $e entries = $f folders"
          else
              echo "kill $k at ${delay} s (last folder ${at:-none}): DIFFERS ($e entries, $f folders)"
              diff <(digest "$work/run") "$work/ref.sum" | head; fail=1
          fi
      done
    done
  done
done
echo "== $total kills, $([ $fail = 0 ] && echo 'all identical' || echo 'FAILURES')"
exit $fail
