#!/usr/bin/env bash
# The real-GPU benchmark in one command.
#
#   scripts/gpu-bench.sh            prepare: build the release binary here, fetch the
#                                   Vulkan loader a driver-only GPU machine lacks, and
#                                   print the paths to copy there and the command to run
#   scripts/gpu-bench.sh run OUT    run the benchmark into the folder OUT (on the GPU
#                                   machine; here it runs the same steps on lavapipe)
#
# A machine that has only the NVIDIA driver has no Vulkan loader (libvulkan.so.1):
# Debian's libvulkan1 for amd64 is downloaded here and unpacked there with
# `dpkg -x` into .gpu-bench/root, found through LD_LIBRARY_PATH, so nothing is
# installed system-wide. What `run` measures: `subdiv info`, every workload on
# every backend (`bench --backend all --runs 5 --json`), every workload again
# on the GPU with the option built for real GPUs (`--gpu-tiles`: workgroup
# tiles, rows named gpu-tiles) and W6 on the general 2D kernel plain and
# tiled (`--no-separable`, where tiles apply in full), W4 alone on the GPU
# (untiled where the card's storage bindings hold its 1 GiB output: the JSON
# says whether it tiled), and an 8192×8192 render of a 9-level surface (the
# grid is drawn from the GPU buffer, so it must fit one storage binding:
# lavapipe holds 128 MiB). Kernel times come from GPU timestamp queries where
# the card offers them (`kernel timer:` in info.txt, `kernel_timer` per row of
# the JSON; `kernel_host_s` is the host's clock for the same runs); set
# SUBDIV_GPU_TIMESTAMPS=off to time by the host's clock instead.
set -euo pipefail
root=$(git rev-parse --show-toplevel)
cd "$root"
dir=.gpu-bench
bin=target/release/subdiv

prepare() {
    mkdir -p "$dir"
    if ! ls "$dir"/libvulkan1_*.deb >/dev/null 2>&1; then
        mkdir -p /tmp/subdiv-apt-amd64/partial
        local o='-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 -oDir::State::Lists=/tmp/subdiv-apt-amd64 -oAPT::Sandbox::User=root'
        # shellcheck disable=SC2086
        apt-get $o update -qq
        # shellcheck disable=SC2086
        (cd "$dir" && apt-get $o download libvulkan1 >/dev/null)
    fi
    cargo build --release --quiet
    ls -la "$bin" "$dir"/*.deb
    cat <<EOF

Copy these (untracked) paths with the working tree: $dir $bin
Then, on the GPU machine, from the repository's root (about 6 minutes on a
data-centre card; OUT is any empty folder):

  scripts/gpu-bench.sh run \$OUT

If the machine does not find its driver alone, name its manifest first, e.g.
  export VK_DRIVER_FILES=/usr/share/vulkan/icd.d/nvidia_icd.json
EOF
}

run() {
    local out=${1:?usage: scripts/gpu-bench.sh run OUT}
    mkdir -p "$out"
    [ -x "$bin" ] || { echo "no $bin: run scripts/gpu-bench.sh (prepare) first" >&2; exit 2; }
    if ! ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1 '; then
        for f in "$dir"/libvulkan1_*.deb; do
            [ -e "$f" ] || { echo "no Vulkan loader and no $dir/libvulkan1_*.deb: run prepare first" >&2; exit 2; }
            dpkg -x "$f" "$dir/root"
        done
        export LD_LIBRARY_PATH="$root/$dir/root/usr/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    fi
    if command -v nvidia-smi >/dev/null; then
        nvidia-smi --query-gpu=name,memory.total,clocks.max.memory --format=csv | tee "$out/nvidia-smi.txt"
    fi
    "$bin" info 2>&1 | tee "$out/info.txt"
    "$bin" bench --backend all --runs 5 --json "$out/bench.json" 2>&1 | tee "$out/bench.txt"
    "$bin" bench --backend gpu --gpu-tiles --runs 5 --json "$out/bench-tiles.json" 2>&1 | tee "$out/bench-tiles.txt"
    for t in "" tiles; do
        # shellcheck disable=SC2086
        "$bin" bench --workload W6 --backend gpu --no-separable ${t:+--gpu-$t} --runs 5 \
            --json "$out/w6-general${t:+-$t}.json" 2>&1 | tee "$out/w6-general${t:+-$t}.txt"
    done
    "$bin" bench --workload W4 --backend gpu --runs 5 --json "$out/w4.json" 2>&1 | tee "$out/w4.txt"
    "$bin" render --grid --input assets/table5.csv --levels 9 --size 8192x8192 \
        --backend gpu --output "$out/surface.png" 2>&1 | tee "$out/render.txt"
    echo "kernel timers in bench.json:" $(grep -o '"kernel_timer": "[a-z]*"' "$out/bench.json" | sort | uniq -c)
    echo "results in $out: info.txt bench{,-tiles}.{txt,json} w6-general{,-tiles}.{txt,json} w4.{txt,json} render.txt surface.png"
}

case "${1:-prepare}" in
    prepare) prepare ;;
    run) shift; run "$@" ;;
    *) echo "usage: scripts/gpu-bench.sh [prepare | run OUT]" >&2; exit 2 ;;
esac
