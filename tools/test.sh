#!/usr/bin/env bash
# Runs every test: formatting and lints (fail fast), the generated-file drift checks, the Rust unit and
# integration tests, packaging (linux64 and win64 in each .fmu), fmpy/fmutool validation, the Python (fmpy)
# tests and the cross-platform tests (the Windows builds under Wine, aarch64 under qemu: docs/platforms.md).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$REPO_ROOT"

echo "== format and lints"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked --features integration-tests/cross-platform -- -D warnings

echo "== model description drift"
cargo test --locked -p fmu-vehicle -p fmu-driver -p fmu-cyclesource -p fmu-citybus -p fmu-electrictruck -p fmu-deliveryvan --test model_description

echo "== package the FMUs (linux64 and win64)"
bash tools/cross.sh --out target/fmu

echo "== Rust tests"
FMU_DIR="$REPO_ROOT/target/fmu" cargo test --workspace --locked --no-fail-fast

echo "== cross-platform tests"
bash tools/cross.sh test target/fmu

echo "== Python tests (fmpy)"
FMU_DIR="$REPO_ROOT/target/fmu" python -m pytest -q tests/python
