"""What ``usv-swarm`` tells each follower beyond its slot, and the leader link between them.

- ``controller_params(scn)``: every controller row whose value in the swarm's scenario (its
  practical preset, with [impairments.model] applied) differs from what the autopilot flies by
  default, so the processes run the controller ``usv-sim run`` runs.
- ``--leader-link SPEC`` (real time): one ``sitl_plant.process.link_proxy`` per follower, between
  the leader's udpout and the follower's udpin, impairing the real MAVLink link (rate, bursty
  loss, latency); the leader sends to ``proxy_port`` = the follower's peer port + PROXY_OFFSET.
  The followers are told the link: LEAD_LATENCY_S, and LEAD_EXTRAP_S / FS_LEAD_TMO_S over six
  message periods (a Gilbert-Elliott burst of five losses is not rare at 20 %). SPEC is in sim
  time; with --speedup the proxy gets it in wall-clock units (``wire_spec``).
"""

from __future__ import annotations

import sys

from autopilot.param_store import ParamStore
from sitl_plant.impairments import LeaderLinkImpairment

PROXY_OFFSET = 5000


def controller_params(scn) -> dict:
    """{NAME: value} of the rows that differ from the autopilot's defaults (enums by value)."""
    out = {}
    for key, value in scn.follower_controller().as_dict().items():
        name = key.upper()
        if value != ParamStore.default(name):
            out[name] = int(value) if hasattr(value, "value") else value
    return out


def leader_link_params(cfg: LeaderLinkImpairment) -> dict:
    horizon = max(ParamStore.default("LEAD_EXTRAP_S"), 6.0 / cfg.rate_hz)
    return {"LEAD_LATENCY_S": cfg.latency_s, "LEAD_EXTRAP_S": horizon,
            "FS_LEAD_TMO_S": max(ParamStore.default("FS_LEAD_TMO_S"), horizon)}


def proxy_port(peer_port: int) -> int:
    return peer_port + PROXY_OFFSET


def wire_spec(cfg: LeaderLinkImpairment, speedup: float) -> str:
    """The proxy's spec in wall-clock units: --leader-link is in sim time (rate per sim second,
    latency in sim seconds); a real-time swarm at --speedup X runs X sim seconds per wall second,
    and the proxy's clocks (its delay queue, the leader's time_boot_ms) are wall clocks."""
    return (f"loss={cfg.loss!r},latency_ms={cfg.latency_s * 1e3 / speedup!r},rate_hz={cfg.rate_hz * speedup!r},"
            f"burst={cfg.burst_len!r},seed={cfg.seed}")


def proxy_argv(cfg: LeaderLinkImpairment, speedup: float, peer_port: int, leader_id: int, index: int) -> list[str]:
    return [sys.executable, "-m", "sitl_plant.process.link_proxy", "--listen", f"127.0.0.1:{proxy_port(peer_port)}",
            "--to", f"127.0.0.1:{peer_port}", "--leader", str(leader_id), "--spec", wire_spec(cfg, speedup),
            "--index", str(index)]
