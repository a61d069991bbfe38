#!/usr/bin/env bash
# Installs everything (scripts/install.sh) and runs the main job: one episode of the default scene.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
. .venv/bin/activate
exec mrg-run --scene kitchen-demo "$@"
