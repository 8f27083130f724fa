#!/usr/bin/env bash
# One-command SITL swarm: the plant, the leader and N follower autopilots, each with its own
# config and MCAP log in logs/<timestamp>/, a summary at the end. Bootstraps .venv on first use.
#   deploy/sitl/swarm.sh [--scenario paper-line|paper-circle|FILE] [-n/--count N] [-I N]
#                        [--lockstep] [--speedup X] [--duration S] [--log-dir DIR]
#                        [--out udp:HOST:PORT ...] [-L lat,lon[,alt,heading]] [-w/--wipe]
#                        [--gcs-port 14550] [--zenoh-port 7447] [--peer-base-port 15600]
#   (usv-swarm --help; -I N moves every port, 10 per instance: gcs_tools/swarm_instance.py)
# Ctrl-C (or SIGTERM, or the end of --duration) stops everything and prints the summary.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
"$root/deploy/bootstrap.sh" sitl
cd "$root"
exec "$root/.venv/bin/usv-swarm" "$@"
