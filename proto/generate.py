"""Regenerate the Python protobuf modules of every schema in proto/ into autopilot/msgs/.

    .venv/bin/python proto/generate.py [--out DIR]

Uses the protoc bundled with grpcio-tools (pinned in the dev extra, so the output is
reproducible); tests/test_proto.py regenerates into a temporary folder and fails when the
committed modules drift from the .proto sources.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parent / "autopilot" / "msgs"


def generate(out: Path) -> list[Path]:
    from grpc_tools import protoc

    out.mkdir(parents=True, exist_ok=True)
    protos = sorted(p.name for p in HERE.glob("*.proto"))
    rc = protoc.main(["protoc", f"-I{HERE}", f"--python_out={out}", f"--pyi_out={out}", *protos])
    if rc != 0:
        raise SystemExit(f"protoc failed with exit code {rc}")
    return sorted(out.glob("*_pb2.py*"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args()
    for p in generate(args.out):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
