#!/usr/bin/env bash
# Checks the rules of ARCHITECTURE.md that the compiler does not: one wgpu and one egui in
# the lock file (egui's wgpu integration fixes the wgpu version), and no GPU, window or UI
# crate below `render` (ik, planner and agents build and run headless).
set -euo pipefail
cd "$(dirname "$0")/.."

fail=0
for name in wgpu egui; do
    n=$(grep -c "^name = \"$name\"$" Cargo.lock || true)
    if [ "$n" != 1 ]; then
        echo "Cargo.lock holds $n copies of $name; ARCHITECTURE.md allows one" >&2
        fail=1
    fi
done
forbidden='^(wgpu|wgpu-core|wgpu-hal|egui|eframe|egui-wgpu|egui-winit|winit|rodio|cpal|gltf|naga)$'
for crate in ik stick-solo-planner stick-solo-agents; do
    deps=$(cargo tree -p "$crate" --all-features --edges normal,build --prefix none --format '{p}' --locked \
        | awk '{print $1}' | sort -u)
    bad=$(printf '%s\n' "$deps" | grep -E "$forbidden" || true)
    if [ -n "$bad" ]; then
        echo "$crate depends on $(echo $bad | tr '\n' ' ')- no GPU, window or UI crate may be below render" >&2
        fail=1
    fi
done
# Nothing depends on render but the app.
users=$(cargo tree -i stick-solo-render --workspace --all-features --edges normal,build,dev --prefix none --depth 1 \
    --format '{p}' --locked | awk '{print $1}' | sort -u | grep -v -E '^(stick-solo-render|sandbox)$' || true)
if [ -n "$users" ]; then
    echo "$(echo $users) depend on render; only the sandbox app may" >&2
    fail=1
fi
[ "$fail" = 0 ] && echo "architecture: one wgpu, one egui; ik, planner and agents headless; only the app uses render"
exit "$fail"
