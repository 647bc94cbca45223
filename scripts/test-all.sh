#!/usr/bin/env bash
# Runs every test of codend from a fresh clone: the Rust tests (library, CLI, in-process C ABI)
# and the fmpy tests of the packaged FMU. Installs what it needs: the release build, CodEnd.fmu,
# and a Python venv (.venv) with pinned fmpy and pytest.
#
#   bash scripts/test-all.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

echo "== release build (CLI and the FMU's cdylib)"
cargo build --release --locked

echo "== Rust tests"
cargo test --release --locked

echo "== package CodEnd.fmu"
./target/release/codend fmu --out CodEnd.fmu

echo "== Python environment (pinned fmpy, pytest)"
bash scripts/python-env.sh

echo "== fmpy tests"
CODEND_FMU="$root/CodEnd.fmu" CODEND_CLI="$root/target/release/codend" \
    .venv/bin/python -m pytest tests/python -q -p no:cacheprovider
