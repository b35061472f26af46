#!/usr/bin/env bash
# Does what CI does, in the same order: formatting, lints, docs, benches compile, tests.
# Run it from anywhere: `bash scripts/check.sh`.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (all targets, all features, -D warnings)"
cargo clippy --workspace --all-targets --all-features --locked -- -D warnings

step "cargo doc (-D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --all-features --locked

step "benches compile"
cargo bench --workspace --all-features --locked --no-run

step "tests (the README's test command)"
cargo test --workspace --all-features --locked
