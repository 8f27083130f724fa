"""The committed generated modules match the .proto sources; every payload is versioned."""

import subprocess
import sys

import pytest

import autopilot.msgs as msgs
from conftest import ROOT

MESSAGES = [msgs.VesselState, msgs.ActuatorCommand, msgs.ControllerStatus, msgs.SimClock, msgs.EnvironmentLoads,
            msgs.PlantTick]


def test_generated_code_has_not_drifted(tmp_path):
    p = subprocess.run([sys.executable, str(ROOT / "proto" / "generate.py"), "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    fresh = sorted(f.name for f in tmp_path.glob("*_pb2.py*"))
    committed = sorted(f.name for f in (ROOT / "autopilot" / "msgs").glob("*_pb2.py*"))
    assert fresh == committed, "a .proto was added or removed: run proto/generate.py"
    for name in fresh:
        assert (tmp_path / name).read_bytes() == (ROOT / "autopilot" / "msgs" / name).read_bytes(), (
            f"{name} drifted from proto/: run .venv/bin/python proto/generate.py")
    protos = sorted(p.stem for p in (ROOT / "proto").glob("*.proto"))
    assert [f"{p}_pb2.py" for p in protos] == [n for n in fresh if n.endswith(".py")]


@pytest.mark.parametrize("cls", MESSAGES)
def test_every_payload_is_versioned_and_round_trips(cls):
    assert cls.DESCRIPTOR.fields_by_name["schema_version"].number == 1
    m = cls(schema_version=msgs.SCHEMA_VERSION)
    assert cls.FromString(m.SerializeToString()) == m
    assert cls.DESCRIPTOR.full_name.startswith("usv.v1.")
    fds = msgs.file_descriptor_set(cls)
    assert len(fds) > 50
