#!/bin/bash
# The opt-in fused path (--backend cpu-fma) against the exact one, at the
# level of evolutions (docs/PERFORMANCE.md, "The opt-in fused path"):
# 1. `gpuevo reproduce --seed S --backend B` for S in REPRO_SEEDS, both
#    backends alternated (the reproductions also give each preset's evolve
#    configuration);
# 2. `gpuevo evolve --config OUT/cpu-S0/PRESET/evolve/config.toml --seed S`
#    for S in EVOLVE_SEEDS, both presets and backends;
# 3. every champion of 1 and 2 evaluated with both arithmetics
#    (`gpuevo eval CHAMPION --runs 4000 --seed 7 --backend B`, the same
#    starts): rows in OUT/rows.txt;
# then `python3 scripts/fma-study/analyse.py OUT` (numpy, scipy) prints the
# two tables. About 50 minutes on 2 cores with the defaults
# (GENERATIONS=N runs shorter evolutions, for a quick look).
#
#   [REPRO_SEEDS=".."] [EVOLVE_SEEDS=".."] [GENERATIONS=N] scripts/fma-study/run.sh GPUEVO_BIN OUT
set -euo pipefail
B=${1:?usage: run.sh GPUEVO_BIN OUT}
O=${2:?usage: run.sh GPUEVO_BIN OUT}
REPRO_SEEDS=${REPRO_SEEDS:-"11 12 13 14 20 26"}
EVOLVE_SEEDS=${EVOLVE_SEEDS:-"32 38 44 50"}
GEN=()
if [ -n "${GENERATIONS:-}" ]; then GEN=(--generations "$GENERATIONS"); fi
mkdir -p "$O"
first=""
for s in $REPRO_SEEDS; do
  first=${first:-$s}
  for b in cpu cpu-fma; do
    "$B" reproduce "${GEN[@]}" --seed "$s" --backend "$b" --out "$O/repro-$b-$s" -q > "$O/repro-$b-$s.log" 2>&1
  done
done
for s in $EVOLVE_SEEDS; do
  for preset in low high; do
    for b in cpu cpu-fma; do
      "$B" evolve --config "$O/repro-cpu-$first/$preset/evolve/config.toml" --seed "$s" \
        --backend "$b" --out "$O/evolve-$b-$preset-$s" -q > "$O/evolve-$b-$preset-$s.log" 2>&1
    done
  done
done
: > "$O/rows.txt"
for d in "$O"/repro-* "$O"/evolve-*; do
  [ -d "$d" ] || continue
  case $(basename "$d") in *cpu-fma-*) evolved=cpu-fma ;; *) evolved=cpu ;; esac
  for preset in low high; do
    for g in "$d"/$preset/evolve/champion_e*.json "$d"/champion_e*.json; do
      [ -f "$g" ] || continue
      case "$d" in *evolve-*-$preset-*|*repro-*) ;; *) continue ;; esac
      for b in cpu cpu-fma; do
        out=$("$B" eval "$g" --preset "$preset" --runs 4000 --seed 7 --backend "$b" --json -q 2>/dev/null | tr -d '\n')
        echo "$evolved $preset $g $b $out" >> "$O/rows.txt"
      done
    done
  done
done
echo "rows: $O/rows.txt; now: python3 scripts/fma-study/analyse.py $O"
