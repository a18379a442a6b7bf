#!/usr/bin/env bash
# Packs what scripts/device-check.sh needs on a bare GPU machine (no Rust
# toolchain, no network, at most 64 MiB sent there) into device-check-pack/
# (ignored by git): the release binary, the integration-test binary
# (tests/it, found from cargo's JSON output), the device-check script, and
# the Vulkan/EGL loader packages fetched here with `apt-get download`
# (libvulkan1, libglvnd0, libegl1, libgl1, libgles2, ... : an NVIDIA driver
# brings its ICD, not the loaders). Prints the pack's size and the size
# of what would travel (tracked files + the pack), each of which must stay
# within 64 MiB.
#
#   scripts/pack-device-check.sh            # then copy device-check-pack/ to the GPU machine
#   PACK=/some/dir scripts/pack-device-check.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PACK=${PACK:-device-check-pack}
LIMIT=$((64 * 1024 * 1024))

echo "== building the release binary and the integration-test binary"
cargo build --release --bin gpuevo 2>&1 | tail -1
# the test binary of tests/it: the executable of the `it` test target
it_bin=$(cargo test --release --test it --no-run --message-format=json 2>/dev/null |
  python3 -c '
import json, sys
for line in sys.stdin:
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if m.get("reason") == "compiler-artifact" and m.get("target", {}).get("name") == "it" \
            and "test" in m["target"].get("kind", []) and m.get("executable"):
        print(m["executable"])
')
if [ -z "$it_bin" ] || [ ! -x "$it_bin" ]; then
  echo "no integration-test executable in cargo's output" >&2
  exit 1
fi
echo "test binary: $it_bin"

rm -rf "$PACK"
mkdir -p "$PACK/bin" "$PACK/debs"
cp target/release/gpuevo "$PACK/bin/gpuevo"
cp "$it_bin" "$PACK/bin/it"
strip "$PACK/bin/gpuevo" "$PACK/bin/it" 2>/dev/null || true
cp scripts/device-check.sh "$PACK/device-check.sh"
chmod +x "$PACK/device-check.sh" "$PACK/bin/"*

echo "== loader packages (apt-get download)"
# The Vulkan loader, glvnd's dispatch libraries (which NVIDIA's
# libGLX_nvidia/libEGL_nvidia need) and the X client libraries libglx0
# links; no Mesa driver (the NVIDIA driver is the ICD there).
pkgs="libvulkan1 libglvnd0 libegl1 libgl1 libglx0 libgles2 libopengl0 libx11-6 libxext6 libxcb1 libxau6 libxdmcp6 libbsd0 libmd0"
if ! (cd "$PACK/debs" && apt-get download $pkgs >/dev/null 2>&1); then
  echo "apt-get download failed; run apt-get update once, then again" >&2
  (cd "$PACK/debs" && apt-get download $pkgs)
fi
ls "$PACK/debs"

{
  echo "commit $(git rev-parse HEAD)$(git diff --quiet HEAD -- src shaders tests Cargo.toml Cargo.lock || echo ' (with uncommitted changes)')"
  echo "packed $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(uname -srm)"
  echo "rustc $(rustc --version)"
  echo "glibc needed by the binaries: $(objdump -T "$PACK/bin/gpuevo" "$PACK/bin/it" 2>/dev/null | grep -o 'GLIBC_[0-9.]*' | sort -uV | tail -1)"
  (cd "$PACK" && sha256sum bin/* debs/* device-check.sh)
} > "$PACK/MANIFEST"
cat "$PACK/MANIFEST"

pack_bytes=$(du -sb "$PACK" | cut -f1)
tracked_bytes=$(git ls-files -z | xargs -0 du -cb 2>/dev/null | tail -1 | cut -f1)
total=$((pack_bytes + tracked_bytes))
printf '== pack %s: %.1f MiB; tracked files %.1f MiB; together %.1f MiB (limit 64 MiB)\n' \
  "$PACK" "$(echo "$pack_bytes / 1048576" | bc -l)" "$(echo "$tracked_bytes / 1048576" | bc -l)" \
  "$(echo "$total / 1048576" | bc -l)"
if [ "$total" -gt "$LIMIT" ]; then
  echo "too large to send" >&2
  exit 1
fi
echo "run it there: $PACK/device-check.sh  (OUT=results folder; see the script's header)"
