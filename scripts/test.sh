#!/usr/bin/env bash
# Installs everything (scripts/install.sh) and runs the whole test suite, slow tests included.
# pytest's exit code 5 ("no tests collected") is a failure here, as it is for CI.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
. .venv/bin/activate
set +e
python -m pytest -q -ra "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then echo "pytest collected no tests: failing" >&2; exit 1; fi
exit "$rc"
