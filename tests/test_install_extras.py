"""What each command installs (pyproject.toml extras, deploy/*.sh): the main command stays light
(no MAVProxy, no GUI toolkits), and the test command installs every extra the tests import."""

import re
import tomllib

from conftest import ROOT

PROJECT = "usv-formation-autopilot"
HEAVY = {"mavproxy", "mavsdk", "opencv-python", "vtk", "wxpython", "pyqt5", "pyside6"}


def _name(req: str) -> str:
    return re.split(r"[<>=!~;\[ ]", req, maxsplit=1)[0].strip().lower()


def _closure(extras: set[str]) -> set[str]:
    """Every distribution name the project's own dependencies and the given extras name,
    following self-references such as usv-formation-autopilot[sim]."""
    proj = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    opt = proj["optional-dependencies"]
    names, todo, seen = {_name(r) for r in proj["dependencies"]}, list(extras), set()
    while todo:
        e = todo.pop()
        assert e in opt, f"unknown extra {e!r}"
        seen.add(e)
        for r in opt[e]:
            if _name(r) == PROJECT:
                todo += [x for x in re.search(r"\[(.*)\]", r).group(1).split(",") if x not in seen]
            else:
                names.add(_name(r))
    return names


def _bootstrap_extras(script: str) -> set[str]:
    line = next(l for l in (ROOT / script).read_text().splitlines() if "deploy/bootstrap.sh\"" in l)
    return set(line.split("bootstrap.sh\"", 1)[1].split())


def test_the_main_command_installs_no_interop_client_or_gui_toolkit():
    extras = _bootstrap_extras("deploy/sitl/swarm.sh")
    assert extras, "swarm.sh names its extras"
    heavy = _closure(extras) & HEAVY
    assert not heavy, f"deploy/sitl/swarm.sh would install {heavy}"
    assert "matplotlib" not in _closure(extras), "figures are an extra: the swarm's summary is a table"
    assert "foxglove-sdk" not in _closure(extras), "the live view's 55 MB server is the foxglove extra"
    assert "foxglove-schemas-protobuf" in _closure(extras), "every MCAP's viewer channels need the schemas"


def test_the_test_command_installs_every_extra():
    opt = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert _bootstrap_extras("deploy/test.sh") == set(opt), "deploy/test.sh installs all extras"
    assert {"mavproxy", "mavsdk"} <= _closure(set(opt)), "the interop tests' clients"
