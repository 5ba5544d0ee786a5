#!/usr/bin/env bash
# Sets everything up, then runs the main job: the three MCAs on the shipped scenario.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/hexmca compare --out results "$@"
