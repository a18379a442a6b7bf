#!/usr/bin/env bash
# The GPU check, run on a bare GPU machine from the folder that
# scripts/pack-device-check.sh made (no Rust toolchain, no network there):
#
#   device-check-pack/device-check.sh            # results in $OUT (default: device-check-pack/out)
#
# 1. unpacks the Vulkan/EGL loaders it carries (dpkg -x into a local folder,
#    LD_LIBRARY_PATH) where the machine has none, and points the loader at
#    the NVIDIA driver's ICD (/usr/share/vulkan/icd.d, /etc/vulkan/icd.d or
#    /usr/local/nvidia/share/vulkan/icd.d, else one written for the
#    driver's libGLX_nvidia.so.0);
# 2. prints the host, the adapters and their limits (`gpuevo adapters`);
# 3. runs the GPU parity tests of the packed integration-test binary
#    (robot, plume and RNG parity, the device-sized batches, naga
#    validation and layouts) on the adapter wgpu picks (hardware first);
# 4. `gpuevo bench --backend gpu` at 8k / 64k / 1M / 4M robots (end-to-end
#    and kernel seconds), and at 64k / 1M the kernel's variants (weights in
#    private or workgroup memory, naga's loop bounding on or off);
# 5. `gpuevo evolve --evolutions 64 --generations 20` on the CPU and then on
#    the GPU, on the same cached scenarios (the CPU run generates them);
# 6. plume generation for both models on both backends, low and high.
#
# Results, a few small files in $OUT: log.txt (everything in short),
# parity.txt, bench_robots.json, bench_variants.json, evolve.txt,
# bench_plume.json. The scenario cache lives outside $OUT, in
# $DEVCHECK_CACHE (default /tmp/gpuevo-devcheck/cache); run folders and the
# unpacked loaders in $DEVCHECK_WORK (default /tmp/gpuevo-devcheck). Every
# step has a time limit (the whole check ends within about 9 minutes on an
# H100; DEVCHECK_TIMEOUT_SCALE multiplies the limits), and a failing step
# is reported and the next one runs. DEVCHECK_QUICK=1 shrinks the sizes
# (8k / 64k robots, 4 evolutions of 2 generations, 120 plume frames) for a
# proof run on a software adapter; DEVCHECK_FORCE_LOADERS=1 uses the packed
# loaders even where the system has its own.
set -uo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=${OUT:-$HERE/out}
WORK=${DEVCHECK_WORK:-/tmp/gpuevo-devcheck}
export GPUEVO_CACHE=${DEVCHECK_CACHE:-$WORK/cache}
QUICK=${DEVCHECK_QUICK:-0}
SCALE=${DEVCHECK_TIMEOUT_SCALE:-1}
BIN=$HERE/bin/gpuevo
IT=$HERE/bin/it
mkdir -p "$OUT" "$WORK" "$GPUEVO_CACHE"
LOG=$OUT/log.txt
: > "$LOG"
say() { echo "$@" | tee -a "$LOG"; }
t0=$(date +%s)
status=0
# step NAME SECONDS CMD...: runs CMD under a time limit, notes how it ended
step() {
  local name=$1 secs=$2
  shift 2
  local s=$(date +%s)
  timeout --kill-after=10 $((secs * SCALE)) "$@"
  local rc=$?
  say "-- $name: exit $rc after $(($(date +%s) - s)) s (limit $((secs * SCALE)) s)"
  [ $rc -eq 0 ] || status=1
  return 0
}

if [ "$QUICK" = 1 ]; then
  BATCHES=8192,65536
  VARIANT_BATCHES=8192
  EVOS=4
  GENS=2
  FRAMES=120
else
  BATCHES=8192,65536,1048576,4194304
  VARIANT_BATCHES=65536,1048576
  EVOS=64
  GENS=20
  FRAMES=600
fi

say "== gpuevo device check $(date -u +%Y-%m-%dT%H:%M:%SZ), quick=$QUICK"
say "$(head -4 "$HERE/MANIFEST" 2>/dev/null)"
say "host: $(uname -srm), $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo)"
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>&1 | tee -a "$LOG"

echo "== loaders" | tee -a "$LOG"
sysroot=$WORK/sysroot
have() { ldconfig -p 2>/dev/null | grep -q "$1"; }
if [ "${DEVCHECK_FORCE_LOADERS:-0}" = 1 ] || ! have libvulkan.so.1 || ! have libEGL.so.1 || ! have libGLdispatch.so.0; then
  mkdir -p "$sysroot"
  for f in "$HERE"/debs/*.deb; do dpkg -x "$f" "$sysroot"; done
  export LD_LIBRARY_PATH=$sysroot/usr/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
  say "loaders unpacked from $(ls "$HERE"/debs | wc -l) packages into $sysroot (LD_LIBRARY_PATH)"
else
  say "the system's Vulkan and EGL loaders"
fi
# the NVIDIA driver's libraries, where a container mounts them aside
if [ -d /usr/local/nvidia/lib64 ] && ! have libGLX_nvidia.so.0; then
  export LD_LIBRARY_PATH=/usr/local/nvidia/lib64${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
fi
icd=""
for d in /usr/share/vulkan/icd.d /etc/vulkan/icd.d /usr/local/share/vulkan/icd.d; do
  for f in "$d"/*nvidia*.json; do [ -e "$f" ] && icd=${icd:-$f}; done
done
if [ -z "$icd" ]; then
  for f in /usr/local/nvidia/share/vulkan/icd.d/*nvidia*.json /usr/local/nvidia/etc/vulkan/icd.d/*nvidia*.json; do
    [ -e "$f" ] && icd=${icd:-$f}
  done
  if [ -z "$icd" ]; then
    lib=$(ldconfig -p 2>/dev/null | grep -o '/[^ ]*libGLX_nvidia.so.0' | head -1)
    [ -z "$lib" ] && [ -e /usr/local/nvidia/lib64/libGLX_nvidia.so.0 ] && lib=/usr/local/nvidia/lib64/libGLX_nvidia.so.0
    if [ -n "$lib" ]; then
      icd=$WORK/nvidia_icd.json
      printf '{"file_format_version": "1.0.0", "ICD": {"library_path": "%s", "api_version": "1.3.0"}}\n' "$lib" > "$icd"
    fi
  fi
  if [ -n "$icd" ]; then
    export VK_DRIVER_FILES=$icd VK_ICD_FILENAMES=$icd
  fi
fi
if [ -n "$icd" ]; then
  say "NVIDIA Vulkan ICD: $icd"
else
  say "no NVIDIA Vulkan ICD; the loader's own search finds: $(ls /usr/share/vulkan/icd.d /etc/vulkan/icd.d 2>/dev/null | grep json | tr '\n' ' ')"
fi
for f in /usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json; do
  if [ -e "$f" ] && [ ! -e /usr/share/glvnd/egl_vendor.d/10_nvidia.json ]; then
    export __EGL_VENDOR_LIBRARY_FILENAMES=$f
  fi
done

echo "== adapters" | tee -a "$LOG"
"$BIN" adapters 2>&1 | grep -v XDG_RUNTIME_DIR | tee -a "$LOG"

echo "== GPU parity tests (packed test binary)" | tee -a "$LOG"
# the tests that need the GPU or the kernels' sources compiled in (not the
# ones that read the source tree or run the gpuevo binary by its build path)
step parity 200 "$IT" --test-threads=4 --nocapture \
  robot_parity:: plume_parity:: rng_parity:: gpu_batch:: \
  shaders::every_kernel shaders::robot_struct shaders::plume_struct shaders::generated \
  > "$OUT/parity.txt" 2>&1
grep -E "^test .*(ok|FAILED)$|^test result|GPU tests run on|bit-identical|Kolmogorov|exact, |deviating" \
  "$OUT/parity.txt" | grep -v XDG_RUNTIME_DIR | tee -a "$LOG"

summary() {
  # one line per bench row (python3 where the machine has it)
  if command -v python3 >/dev/null; then
    python3 -c '
import json, sys
for path in sys.argv[1:]:
    for line in open(path):
        line = line.strip()
        if not line.startswith("["):
            continue
        for r in json.loads(line):
            k = r.get("kernel") or {}
            if r.get("bench") == "robot_steps":
                ks = r.get("kernel_robot_steps_per_s")
                print("robots %-4s batch %8d %9.1f M/s end-to-end (%.2f s)%s%s" % (r["backend"], r["batch"],
                      r["robot_steps_per_s"] / 1e6, r["seconds"],
                      "; kernel %.3f s, %.1f M/s" % (r["kernel_seconds"], ks / 1e6) if ks else "",
                      "; weights %s, loop bounding %s, pipeline %.2f s" % (k["weights"], k["loop_bounding"], k["pipeline_seconds"]) if k else ""))
            else:
                print("plume  %-4s %-5s %-9s %8.1f frames/s (%d frames in %.2f s%s)" % (r["backend"], r["preset"], r["model"],
                      r["frames_per_s"], r["frames"], r["seconds"],
                      "; kernels %.2f s" % r["kernel_seconds"] if r.get("kernel_seconds") else ""))
' "$@"
  else
    cat "$@"
  fi
}

echo "== robot bench, GPU, batches $BATCHES" | tee -a "$LOG"
step bench-robots 100 bash -o pipefail -c "'$BIN' -q bench --json --backend gpu --batches $BATCHES 2> '$WORK/bench_robots.err' | tr -d '\n' > '$OUT/bench_robots.json'; echo >> '$OUT/bench_robots.json'"
grep -v XDG_RUNTIME_DIR "$WORK/bench_robots.err" | grep -iE "error|panick" | tee -a "$LOG"
summary "$OUT/bench_robots.json" | tee -a "$LOG"

echo "== robot kernel variants, batches $VARIANT_BATCHES" | tee -a "$LOG"
: > "$OUT/bench_variants.json"
for w in workgroup private; do
  for lb in 0 1; do
    step "variant weights=$w loop-bounding=$lb" 40 bash -o pipefail -c "GPUEVO_ROBOT_WEIGHTS=$w GPUEVO_FORCE_LOOP_BOUNDING=$lb '$BIN' -q bench --json --backend gpu --batches $VARIANT_BATCHES 2>> '$WORK/variants.err' | tr -d '\n' >> '$OUT/bench_variants.json'; echo >> '$OUT/bench_variants.json'"
  done
done
summary "$OUT/bench_variants.json" | tee -a "$LOG"

# CPU first: it generates the four scenarios into the shared cache, and the
# GPU run reads the same ones (plume generation is measured on its own
# below; on a software adapter generating 2400 frames takes minutes), so
# the two evolutions see the same plumes and their generations.csv compare
echo "== evolve --evolutions $EVOS --generations $GENS, CPU then GPU (same cached scenarios)" | tee -a "$LOG"
: > "$OUT/evolve.txt"
for b in cpu gpu; do
  echo "### --backend $b" >> "$OUT/evolve.txt"
  step "evolve $b" 60 bash -o pipefail -c "'$BIN' -q evolve --evolutions $EVOS --generations $GENS --backend $b --out '$WORK/evolve-$b' --force >> '$OUT/evolve.txt' 2>&1"
  grep -E "^time:|^champion" "$OUT/evolve.txt" | tail -2 | sed "s/^/$b: /" | tee -a "$LOG"
done
for b in gpu cpu; do
  if [ -f "$WORK/evolve-$b/results.json" ]; then
    echo "### results.json of --backend $b: backend_used, adapter" >> "$OUT/evolve.txt"
    grep -E '"(backend_used|adapter|host_cpu)"' "$WORK/evolve-$b/results.json" >> "$OUT/evolve.txt"
  fi
done
if [ -f "$WORK/evolve-gpu/generations.csv" ] && [ -f "$WORK/evolve-cpu/generations.csv" ]; then
  if cmp -s "$WORK/evolve-gpu/generations.csv" "$WORK/evolve-cpu/generations.csv"; then
    say "evolve: generations.csv identical on GPU and CPU"
  else
    say "evolve: generations.csv differs between GPU and CPU ($(diff "$WORK/evolve-gpu/generations.csv" "$WORK/evolve-cpu/generations.csv" | grep -c '^<') of $(wc -l < "$WORK/evolve-cpu/generations.csv") lines)"
  fi
fi

echo "== plume generation, both models, both backends, $FRAMES frames" | tee -a "$LOG"
: > "$OUT/bench_plume.json"
for p in low high; do
  step "plume $p" 50 bash -o pipefail -c "'$BIN' -q bench --json --what plume --backend all --preset $p --frames $FRAMES 2>> '$WORK/plume.err' | tr -d '\n' >> '$OUT/bench_plume.json'; echo >> '$OUT/bench_plume.json'"
done
summary "$OUT/bench_plume.json" | tee -a "$LOG"

say "== done in $(($(date +%s) - t0)) s, $([ $status = 0 ] && echo 'every step passed' || echo 'some step FAILED (see above)')"
ls -la "$OUT" | tee -a "$LOG"
exit $status
