#!/usr/bin/env bash
# Create or refresh the project's virtual environment (.venv) with the project installed
# (editable) and the extras given as arguments (default: dev). Idempotent and fast when the
# environment already matches pyproject.toml.
#   deploy/bootstrap.sh [EXTRA ...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
extras="${*:-dev}"
extras="${extras// /,}"
py="${PYTHON:-python3}"
venv="$root/.venv"
stamp="$venv/.bootstrap-stamp"
want="$( (cat pyproject.toml; echo "extras=$extras"; "$py" --version 2>&1) | sha256sum | cut -d' ' -f1)"
if [ -x "$venv/bin/python" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
if ! "$py" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)'; then
  echo "bootstrap: Python >= 3.11 is required ($("$py" --version 2>&1))" >&2
  exit 1
fi
echo "bootstrap: setting up $venv (extras: $extras)" >&2
[ -x "$venv/bin/python" ] || "$py" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >&2
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -e ".[${extras}]" >&2
echo "$want" > "$stamp"
