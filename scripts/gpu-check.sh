#!/usr/bin/env bash
# The GPU check of a machine with a hardware GPU, in one call: the GPU tests
# with TAUT_REQUIRE_GPU=1, then `cargo bench --bench gpu`, everything they
# print in one file.
#
#   scripts/gpu-check.sh [FILE]        # default: $OUT/gpu-check.txt when $OUT
#                                      # is set (a lent device), else
#                                      # out/gpu-check.txt
#
# Steps, each with its own time limit so that the whole stays under 8 minutes
# on a 16-core machine:
#   1. Vulkan: when no loader is installed, the one unpacked from .gl/*.deb
#      (see the device notes); the NVIDIA ICD when its file is there.
#   2. Build (release) the integration tests, the binary and the gpu bench,
#      unless TAUT_PREBUILT=DIR names a target/release folder built elsewhere
#      for x86-64 (`taut`, `deps/it-*`, `deps/gpu-*`; carry it).
#   3. The GPU tests (gpu::, gpu_layout::) with TAUT_REQUIRE_GPU=1: no skip.
#   4. The bench (GPU against the CPU engine in the same process).
# Exit status: 0 when every step passed, else that of the first that failed.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
if [ $# -ge 1 ]; then
  file="$1"
elif [ -n "${OUT:-}" ]; then
  file="$OUT/gpu-check.txt"
else
  file="$root/out/gpu-check.txt"
fi
mkdir -p "$(dirname "$file")"
: >"$file"
say() { echo "== $*" | tee -a "$file"; }
status=0
step() { # step NAME SECONDS COMMAND...: runs it, its output into the file
  local name="$1" limit="$2" t0 rc
  shift 2
  say "$name ($(date -u +%H:%M:%S), limit ${limit} s)"
  t0=$(date +%s)
  timeout "$limit" "$@" 2>&1 | tee -a "$file"
  rc=${PIPESTATUS[0]}
  say "$name: exit $rc after $(( $(date +%s) - t0 )) s"
  if [ "$rc" -ne 0 ] && [ "$status" -eq 0 ]; then status=$rc; fi
  return "$rc"
}

# 1. Vulkan
if ! ldconfig -p 2>/dev/null | grep -q libvulkan; then
  if compgen -G ".gl/*.deb" >/dev/null; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
    say "Vulkan loader unpacked from .gl/"
  else
    say "no Vulkan loader installed and no .gl/*.deb to unpack"
  fi
fi
icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f "$icd" ]; then
  export VK_DRIVER_FILES="$icd"
fi
{
  echo "host: $(uname -srm), $(nproc) CPUs"
  command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
  echo "VK_DRIVER_FILES=${VK_DRIVER_FILES:-}"
} 2>&1 | tee -a "$file"

# 2. Build
if [ -n "${TAUT_PREBUILT:-}" ]; then
  bin="$TAUT_PREBUILT"
  it=$(ls -t "$bin"/deps/it-* 2>/dev/null | grep -v '\.d$' | head -1)
  bench=$(ls -t "$bin"/deps/gpu-* 2>/dev/null | grep -v '\.d$' | head -1)
  if [ -z "$it" ] || [ -z "$bench" ] || [ ! -x "$bin/taut" ]; then
    say "TAUT_PREBUILT=$bin lacks taut, deps/it-* or deps/gpu-*"
    exit 2
  fi
  say "prebuilt: $it, $bench"
  tests=("$it" --test-threads 4 gpu)
  bench=("$bench")
elif command -v cargo >/dev/null; then
  step build 300 cargo build --release --bin taut --test it --bench gpu || exit "$status"
  tests=(cargo test --release --test it -- --test-threads 4 gpu)
  bench=(cargo bench --bench gpu)
else
  say "no cargo and no TAUT_PREBUILT: nothing to run"
  exit 2
fi

# 3. Tests (the filter `gpu` selects gpu:: and gpu_layout::)
export TAUT_REQUIRE_GPU=1
step tests 150 "${tests[@]}"

# 4. Bench
step bench 150 "${bench[@]}"

say "gpu-check: $( [ "$status" -eq 0 ] && echo passed || echo "failed (exit $status)" ); figures in $file"
exit "$status"
