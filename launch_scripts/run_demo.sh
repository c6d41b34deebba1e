#!/usr/bin/env bash
# The main job: builds the workspace (release) and starts the node set, each
# node its own process with its parameters from config/, then reports which
# nodes answer over DDS. Pass --keep to leave the nodes running until Ctrl-C.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
cargo build --workspace --release --locked 2>&1 | tail -n 2
export RETRIEVAL_CONFIG_DIR="$repo/config"
if [[ "${1:-}" == "--keep" ]]; then
  exec target/release/retrieval_launch
fi
exec target/release/retrieval_launch --check
