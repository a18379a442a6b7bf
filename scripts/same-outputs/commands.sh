#!/bin/bash
# Runs every command whose outputs a refactoring must keep (plume generate
# and stats, evolve on the CPU and the GPU, eval, moth and FSM optimize and
# eval, compare, merge, trace, the analyses, reproduce) with fixed seeds,
# small sizes and a private scenario cache:
#   commands.sh BIN OUT
# Every output file lands under OUT; the stdout of each command in
# OUT/stdout/<name>.txt (stderr in OUT/stderr/, not compared). Not here on
# purpose: `trace --moth` and `analyze replace`, whose results changed when
# the moth's trace and the shadow network were fixed. Run from the
# repository root (it reads configs/).
set -u
BIN=$(readlink -f "$1")
OUT=$2
rm -rf "$OUT"
mkdir -p "$OUT/stdout" "$OUT/stderr"
C="$OUT/cache"
mkdir -p "$C"
export GPUEVO_CACHE="$C"
fail=0
run() {
  local name=$1
  shift
  echo "== $name: gpuevo $*" >&2
  if ! nice -n 10 "$BIN" --quiet "$@" >"$OUT/stdout/$name.txt" 2>"$OUT/stderr/$name.txt"; then
    echo "   FAILED (exit $?): see $OUT/stderr/$name.txt" >&2
    fail=1
  fi
}
SMALL="--generations 3 --pop 10 --runs 2 --post-runs 6 --test-runs 50"
# plume generate and stats (CPU full length; GPU short)
mkdir -p "$OUT/plume"
run plume_gen_low plume generate --preset low --seed 1 --out "$OUT/plume/low-1.scn" --backend cpu
run plume_gen_high plume generate --preset high --seed 2 --out "$OUT/plume/high-2.scn" --backend cpu
run plume_gen_gpu plume generate --preset high --seed 3 --frames 120 --out "$OUT/plume/high-3-gpu.scn" --backend gpu
run plume_gen_cfg plume generate --config configs/high.toml --seed 4 --frames 60 --out "$OUT/plume/cfg-4.scn" --backend cpu
run plume_stats_low plume stats "$OUT/plume/low-1.scn"
run plume_stats_high_json plume stats "$OUT/plume/high-2.scn" --json --by-x --near 5
run plume_stats_gpu plume stats "$OUT/plume/high-3-gpu.scn" --threshold 10 --json
# evolve: CPU (pygmo+CRN default, paper-text without CRN, high, islands), GPU
run evolve_cpu evolve $SMALL --seed 1 --out "$OUT/evolve_cpu" --backend cpu
run evolve_cpu2 evolve $SMALL --seed 3 --evolutions 2 --out "$OUT/evolve_cpu2" --backend cpu
run evolve_paper evolve $SMALL --seed 5 --ga-variant paper-text --crn false --evolutions 2 --out "$OUT/evolve_paper" --backend cpu
run evolve_high evolve $SMALL --preset high --seed 2 --out "$OUT/evolve_high" --backend cpu
run evolve_islands evolve $SMALL --seed 7 --islands 3 --migrate-every 1 --out "$OUT/evolve_islands" --backend cpu
run evolve_nocrn evolve $SMALL --seed 9 --crn false --evolutions 2 --out "$OUT/evolve_nocrn" --backend cpu
run evolve_gpu evolve $SMALL --seed 1 --evolutions 2 --out "$OUT/evolve_gpu" --backend gpu
run evolve_gpu_paper evolve $SMALL --seed 5 --ga-variant paper-text --crn false --out "$OUT/evolve_gpu_paper" --backend gpu
# a finished run resumed is a no-op
run evolve_resume_done evolve --resume "$OUT/evolve_cpu" --backend cpu
# eval (cpu, gpu, train/plume, save-runs)
mkdir -p "$OUT/eval"
run eval_cpu eval "$OUT/evolve_cpu/champion.json" --runs 200 --json --save-runs "$OUT/eval/cpu.csv" --backend cpu
run eval_gpu eval "$OUT/evolve_cpu/champion.json" --runs 200 --json --save-runs "$OUT/eval/gpu.csv" --backend gpu
run eval_train eval "$OUT/evolve_high/champion.json" --runs 90 --scenario train --start plume --backend cpu
run eval_cfg eval "$OUT/evolve_cpu/champion.json" --config configs/low.toml --runs 30 --json --backend cpu
# moth / fsm optimize and eval
mkdir -p "$OUT/strat"
run moth_opt_low moth optimize --preset low --generations 3 --runs 2 --post-runs 6 --out "$OUT/strat/moth-low.json" --backend cpu
run moth_opt_high moth optimize --preset high --generations 3 --runs 2 --post-runs 6 --seed 4 --out "$OUT/strat/moth-high.json" --backend cpu
run fsm_opt_low fsm optimize --preset low --generations 2 --runs 2 --post-runs 4 --out "$OUT/strat/fsm-low.json" --backend cpu
run fsm_opt_high fsm optimize --preset high --generations 2 --runs 2 --post-runs 4 --out "$OUT/strat/fsm-high.json" --backend cpu
run moth_eval_file moth eval --params "$OUT/strat/moth-low.json" --runs 100 --json
run moth_eval_vals moth eval --preset high --t-m 0.07 --v 0.83 --c-m 20 --turn 47.4 --runs 100
run moth_eval_train moth eval --preset low --t-m 5.01 --v 0.07 --c-m 8.66 --turn 10.94 --runs 60 --scenario train --start random --json
run fsm_eval_low fsm eval --preset low --runs 100 --json
run fsm_eval_high fsm eval --preset high --runs 100
run fsm_eval_side fsm eval --preset high --side left --runs 50 --json
run fsm_eval_file fsm eval --preset high --params "$OUT/strat/fsm-high.json" --runs 50 --json
# compare
mkdir -p "$OUT/compare"
run compare_cpu compare --run "$OUT/evolve_cpu" --moth "$OUT/strat/moth-low.json" --runs 50 --json --save-runs "$OUT/compare/cpu.csv" --cdf "$OUT/compare/cpu.png" --backend cpu
run compare_text compare --run "$OUT/evolve_high" --moth "$OUT/strat/moth-high.json" --fsm "$OUT/strat/fsm-high.json" --runs 40 --backend cpu
run compare_gpu compare --run "$OUT/evolve_gpu" --moth "$OUT/strat/moth-low.json" --runs 40 --json --backend gpu
# merge
run merge merge "$OUT/evolve_cpu" "$OUT/evolve_cpu2" "$OUT/evolve_islands" --out "$OUT/merged"
# trace and analyses (not the moth trace or replace: those change on purpose)
run trace_run trace --run "$OUT/evolve_cpu" --out "$OUT/trace_run" --start-seed 3
run trace_fsm trace --fsm high --out "$OUT/trace_fsm" --start 60,40,3.0
run trace_genome trace --genome "$OUT/evolve_high/champion.json" --out "$OUT/trace_genome" --scenario train --scenario-index 2 --start-mode plume
run an_wind analyze wind-angle --run "$OUT/evolve_cpu" --out "$OUT/an_wind" --runs 4
run an_grid analyze grid --run "$OUT/evolve_high" --out "$OUT/an_grid" --cell 8 --world infinite
run an_grad analyze gradient --fsm low --out "$OUT/an_grad" --runs 6
run an_puffs analyze puffs --run "$OUT/evolve_cpu" --out "$OUT/an_puffs"
# reproduce: 2 evolutions x 3 generations per preset
run reproduce reproduce --evolutions 2 --generations 3 --test-runs 50 --out "$OUT/reproduce" --backend cpu
exit $fail
