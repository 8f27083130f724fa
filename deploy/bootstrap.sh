#!/usr/bin/env bash
# Create or refresh the project's virtual environment (.venv) with the project installed
# (editable) and the extras given as arguments (default: dev). Idempotent and fast when the
# environment already has those extras for this pyproject.toml: the stamp records which extras
# were installed, so the main command (sitl) does not reinstall after the tests' superset
# (every extra), and a later, larger request installs the union.
#   deploy/bootstrap.sh [EXTRA ...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
py="${PYTHON:-python3}"
venv="$root/.venv"
stamp="$venv/.bootstrap-stamp"
want="$( (cat pyproject.toml; "$py" --version 2>&1) | sha256sum | cut -d' ' -f1)"
requested="${*:-dev}"
have=""
if [ -x "$venv/bin/python" ] && [ -f "$stamp" ] && [ "$(head -n1 "$stamp")" = "$want" ]; then
  have="$(sed -n 2p "$stamp")"
fi
missing=""
for e in $requested; do
  case " $have " in *" $e "*) ;; *) missing="$missing $e" ;; esac
done
[ -z "$missing" ] && exit 0
if ! "$py" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)'; then
  echo "bootstrap: Python >= 3.11 is required ($("$py" --version 2>&1))" >&2
  exit 1
fi
all="$(echo $have $requested | tr ' ' '\n' | sort -u | tr '\n' ' ' | sed 's/ $//')"
echo "bootstrap: setting up $venv (extras: $all)" >&2
[ -x "$venv/bin/python" ] || "$py" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >&2
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -e ".[${all// /,}]" >&2
printf '%s\n%s\n' "$want" "$all" > "$stamp"
