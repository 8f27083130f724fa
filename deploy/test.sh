#!/usr/bin/env bash
# The whole test suite: bootstraps .venv (the project with every extra) and runs pytest.
#   deploy/test.sh [PYTEST ARGS ...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/bootstrap.sh" sitl sim gcs dev interop foxglove dist
cd "$root"
exec "$root/.venv/bin/python" -m pytest "$@"
