import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent


def cli(name: str) -> str:
    """Path of a console script installed next to the running interpreter."""
    p = VENV_BIN / name
    return str(p) if p.exists() else name


os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("MAVLINK20", "1")  # test ground stations speak MAVLink 2 like the vehicles
