#!/usr/bin/env bash
# Install the onboard autopilot from a wheel (offline-capable), idempotently.
#
#   install.sh [--prefix ROOT] [--wheel-dir DIR] [--python PY] [--no-index]
#   install.sh uninstall [--prefix ROOT] [--purge]
#
# Creates (under ROOT, default /):
#   opt/usv-autopilot/                 a dedicated venv with the autopilot (usv-autopilot on its bin/)
#   etc/usv-autopilot/                 vessel configs (example.toml, zenoh-peer.json5 copied once)
#   var/lib/usv-autopilot/             parameter files (StateDirectory of the unit)
#   var/log/usv-autopilot/             MCAP logs (LogsDirectory; 30-day retention via tmpfiles.d)
#   etc/systemd/system/usv-autopilot@.service
#   usr/lib/tmpfiles.d/usv-autopilot.conf
# and, when ROOT is / and we are root, the system user `usv`. --prefix installs into a staging
# root (for tests or image building) and never touches the running system.
# --wheel-dir: folder with usv_formation_autopilot-*.whl (and, with --no-index, every dependency
# wheel: build it with `pip wheel . -w DIR` on a machine with network).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
action=install
prefix=/
wheel_dir="$here/../../dist"
python=python3
no_index=0
purge=0
if [ "${1:-}" = "uninstall" ]; then action=uninstall; shift; fi
while [ $# -gt 0 ]; do
  case "$1" in
    --prefix) prefix="$2"; shift 2 ;;
    --wheel-dir) wheel_dir="$2"; shift 2 ;;
    --python) python="$2"; shift 2 ;;
    --no-index) no_index=1; shift ;;
    --purge) purge=1; shift ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "install.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
root="${prefix%/}"
venv="$root/opt/usv-autopilot"
etc="$root/etc/usv-autopilot"
state="$root/var/lib/usv-autopilot"
logs="$root/var/log/usv-autopilot"
unit="$root/etc/systemd/system/usv-autopilot@.service"
tmpf="$root/usr/lib/tmpfiles.d/usv-autopilot.conf"
system=0
if [ -z "$root" ] && [ "$(id -u)" = 0 ]; then system=1; fi

if [ "$action" = uninstall ]; then
  rm -rf "$venv" "$unit" "$tmpf"
  if [ "$purge" = 1 ]; then rm -rf "$etc" "$state" "$logs"; fi
  if [ "$system" = 1 ]; then systemctl daemon-reload 2>/dev/null || true; fi
  echo "uninstalled from ${root:-/} (configs, parameters and logs $( [ "$purge" = 1 ] && echo removed || echo kept ))"
  exit 0
fi

shopt -s nullglob
wheels=("$wheel_dir"/usv_formation_autopilot-*.whl)
if [ ${#wheels[@]} -eq 0 ]; then
  echo "install.sh: no usv_formation_autopilot-*.whl in $wheel_dir (build one: python -m build --wheel)" >&2
  exit 2
fi
wheel="$(ls -t "${wheels[@]}" | head -n 1)"
mkdir -p "$etc" "$state" "$logs" "$(dirname "$unit")" "$(dirname "$tmpf")"
if [ ! -x "$venv/bin/python" ]; then "$python" -m venv "$venv"; fi
pip_args=(--quiet --disable-pip-version-check)
if [ "$no_index" = 1 ]; then pip_args+=(--no-index --find-links "$wheel_dir"); fi
"$venv/bin/python" -m pip install "${pip_args[@]}" --upgrade "$wheel"
install -m 0644 "$here/usv-autopilot@.service" "$unit"
install -m 0644 "$here/tmpfiles.conf" "$tmpf"
install -m 0644 "$here/README.md" "$venv/README-onboard.md"
for f in example.toml zenoh-peer.json5; do
  [ -e "$etc/$f" ] || install -m 0644 "$here/$f" "$etc/$f"   # never overwrite an edited config
done
if [ "$system" = 1 ]; then
  id usv >/dev/null 2>&1 || useradd --system --no-create-home --home-dir /var/lib/usv-autopilot --shell /usr/sbin/nologin usv
  chown -R usv:usv "$state" "$logs"
  chmod 0750 "$state" "$logs"
  systemctl daemon-reload 2>/dev/null || true
  systemd-tmpfiles --create "$tmpf" 2>/dev/null || true
fi
echo "installed $(basename "$wheel") into $venv"
"$venv/bin/usv-autopilot" --version
