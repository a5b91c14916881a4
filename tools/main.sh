#!/usr/bin/env bash
# The main job: build and package the FMUs, run the scenario suite (every scenario with every driver
# controller, in parallel), print the comparison table and write traces, metrics, plots and a report to out/.
# Linux only: it packages for this machine with plain cargo (`bash tools/cross.sh` writes the shipped
# linux64 + win64 FMUs, docs/platforms.md).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$REPO_ROOT"

cargo run --locked --release -p fmu-tools -- package --out target/fmu
cargo run --locked --release -p fmu-tools -- suite --out out "$@"
