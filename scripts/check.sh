#!/usr/bin/env bash
# Does what CI does, in the same order: formatting, lints, docs, packaging, benches compile,
# tests.
# Run it from anywhere: `bash scripts/check.sh`.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (all targets, all features, -D warnings)"
cargo clippy --workspace --all-targets --all-features --locked -- -D warnings

step "the architecture's rules (ARCHITECTURE.md)"
bash scripts/check-architecture.sh

step "cargo doc (-D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --all-features --locked

step "the library crates package for crates.io (ik, stick-solo-planner)"
# Packs each crate as a user would download it and builds it alone: a file outside the
# crate, a missing README or a path-only dependency fails here. `--allow-dirty` lets the
# script run on a work tree with changes; CI's clean clone has none.
cargo package -p ik -p stick-solo-planner --locked --allow-dirty

step "benches compile"
# In the test profile, so that they share every library the tests build next: a release
# build of the workspace would double the run's compile time. `cargo bench` itself builds
# them optimised.
cargo test --workspace --all-features --locked --benches --no-run

step "tests (the README's test command)"
cargo test --workspace --all-features --locked

step "the sandbox window under Xvfb (screenshot not blank)"
if command -v xvfb-run >/dev/null 2>&1; then
    cargo test -p sandbox --test window --all-features --locked -- --ignored
elif [ "${REQUIRE_XVFB:-0}" = 1 ]; then
    echo "xvfb-run is missing" >&2
    exit 1
else
    echo "xvfb-run not installed: skipped here (.ci/run installs it)"
fi
