#!/usr/bin/env bash
# One-command SITL swarm: the plant, the leader and N follower autopilots, each with its own
# config and MCAP log in logs/<timestamp>/, a summary at the end. Bootstraps .venv on first use.
#   deploy/sitl/swarm.sh [--scenario paper-line|paper-circle|FILE] [-n N] [--lockstep]
#                        [--speedup X] [--duration S] [--log-dir DIR] [--gcs-port 14550]
#                        [--zenoh-port 7447] [--peer-base-port 14600]
# Ctrl-C (or SIGTERM, or the end of --duration) stops everything and prints the summary.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
"$root/deploy/bootstrap.sh" sitl
cd "$root"
exec "$root/.venv/bin/usv-swarm" "$@"
