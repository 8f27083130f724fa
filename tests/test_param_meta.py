"""The parameter metadata files a GCS loads (autopilot/metadata/) are generated from the one
table and shipped; they never drift from it."""

import enum
import json
import math

from autopilot import param_meta
from autopilot.param_store import ALL_PARAMS, ParamStore, mav_type


def test_metadata_files_match_the_table():
    assert param_meta.main(["--check"]) == 0, "run: .venv/bin/python -m autopilot.param_meta"


def test_json_metadata_describes_every_row_with_its_range_units_and_values():
    doc = json.loads((param_meta.OUT_DIR / "parameters.json").read_text())
    rows = {d["name"]: d for d in doc["parameters"]}
    assert list(rows) == [p.name for p in ALL_PARAMS]
    for p in ALL_PARAMS:
        d = rows[p.name]
        assert d["type"] == ("Int32" if mav_type(p) == 6 else "Float"), p.name
        assert d.get("units", "") == p.unit and d["shortDesc"] == p.description, p.name
        assert d.get("min", -math.inf) == p.lo and d.get("max", math.inf) == p.hi, p.name
        default = ParamStore.default(p.name)
        assert d.get("default", math.inf) == (default if math.isfinite(default) else math.inf), p.name
        if isinstance(p.kind, type) and issubclass(p.kind, enum.IntEnum):
            assert [(v["value"], v["description"]) for v in d["values"]] == [(int(m), m.name.lower()) for m in p.kind]


def test_apm_xml_parses_as_mavproxy_reads_it():
    from lxml import objectify  # MAVProxy's own parser (param_help.py)

    tree = objectify.fromstring((param_meta.OUT_DIR / "apm.pdef.xml").read_bytes())
    names = [p.get("name").split(":")[1] for p in tree.vehicles.parameters.param]
    names += [p.get("name") for lib in tree.libraries.parameters for p in lib.param]
    assert sorted(names) == sorted(p.name for p in ALL_PARAMS)
