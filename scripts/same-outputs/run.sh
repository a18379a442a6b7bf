#!/bin/bash
# Are two gpuevo binaries behaviour-identical? Runs every command of
# commands.sh (fixed seeds, small sizes, a private scenario cache, CPU and
# the software GPU adapter) with each binary into the same folder (so paths
# inside the outputs are the same), then compares every output file byte
# for byte (compare.py: JSON without date, commit and timings).
#
#   scripts/same-outputs/run.sh OLD_BIN NEW_BIN WORKDIR [SKIP_PREFIX...]
#
# SKIP_PREFIX: outputs not to compare (e.g. stdout/reproduce.txt).
#
# Run it from the repository root (commands.sh reads configs/). About a
# minute per binary on 2 cores; needs llvmpipe or lavapipe for the GPU rows.
set -u
here=$(cd "$(dirname "$0")" && pwd)
old=$(readlink -f "$1")
new=$(readlink -f "$2")
work=$(mkdir -p "$3" && cd "$3" && pwd)
rc=0
for pair in "old:$old" "new:$new"; do
  name=${pair%%:*}
  bin=${pair#*:}
  rm -rf "$work/out" "$work/$name"
  "$here/commands.sh" "$bin" "$work/out" 2>"$work/$name.log" || rc=1
  mv "$work/out" "$work/$name"
done
python3 "$here/compare.py" "$work/old" "$work/new" "${@:4}" || rc=1
exit $rc
