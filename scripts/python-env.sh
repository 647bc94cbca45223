#!/usr/bin/env bash
# Creates the Python environment of the FMU tests and examples in .venv (repo root), once.
#
#   scripts/python-env.sh              fmpy + pytest (what tests/python needs)
#   scripts/python-env.sh --examples   also matplotlib (examples/fmpy_sweep.py draws a PNG)
#
# Idempotent and quiet: a venv that already has the pinned versions is left alone.
# Use it with `.venv/bin/python -m pytest tests/python`.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
# Pins: fmpy's validate_fmu/simulate_fmu/FMU2Slave and the C headers in its c-code folder.
# fmpy pulls its own runtime dependencies (attrs, lxml, numpy, jinja2, lark, msgpack, ...).
pins=("fmpy==0.3.32" "pytest==9.2.0")
if [[ "${1:-}" == "--examples" ]]; then
    pins+=("matplotlib==3.11.2")
fi

if [[ ! -x "$venv/bin/python" ]]; then
    python3 -m venv "$venv"
fi

missing=()
for pin in "${pins[@]}"; do
    name="${pin%%==*}"
    want="${pin##*==}"
    have="$("$venv/bin/python" -m pip show "$name" 2>/dev/null | sed -n "s/^Version: //p" || true)"
    [[ "$have" == "$want" ]] || missing+=("$pin")
done

if ((${#missing[@]})); then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${missing[@]}"
fi
