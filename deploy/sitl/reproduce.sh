#!/usr/bin/env bash
# The main job (until the SITL swarm lands): reproduce the paper's two scenarios with three
# controllers, the practical preset, sensitivity and control-rate sweeps and a random-pose batch,
# in-process, on all cores. Writes runs/reproduce-<timestamp>/REPORT.md with figures and metrics.
#   deploy/sitl/reproduce.sh [--out DIR] [--quick] [--jobs N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
"$root/deploy/bootstrap.sh" sim
cd "$root"
args=("$@")
case " $* " in
  *" --out "*) ;;
  *) args+=(--out "runs/reproduce-$(date +%Y%m%d-%H%M%S)") ;;
esac
exec "$root/.venv/bin/usv-sim" reproduce "${args[@]}"
