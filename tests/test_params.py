"""The validated parameter table (params.py)."""

from __future__ import annotations

import enum
import math

import pytest

from autopilot.control.params import (
    PARAM_TABLE,
    ControllerParams,
    DynamicLaw,
    ParamError,
    ShuntDisc,
    SwitchFn,
    VirtualLaw,
    YawMode,
    markdown_table,
    spec,
)

FLOAT_ROWS = [p for p in PARAM_TABLE if p.kind is float]
INT_ROWS = [p for p in PARAM_TABLE if p.kind is int]
ENUM_ROWS = [p for p in PARAM_TABLE if isinstance(p.kind, type) and issubclass(p.kind, enum.IntEnum)]


def ids(rows):
    return [p.name for p in rows]


def test_every_row_has_a_known_kind():
    assert len(FLOAT_ROWS) + len(INT_ROWS) + len(ENUM_ROWS) == len(PARAM_TABLE)
    assert FLOAT_ROWS and INT_ROWS and ENUM_ROWS


def _out_of_range_values(p):
    """Values just outside [lo, hi] (where the bound is finite) and far outside it."""
    vals = []
    if math.isfinite(p.lo):
        step = max(abs(p.lo) * 1e-6, 1e-9)
        vals += [p.lo - step, p.lo - 1.0, p.lo - 1e6]
    if math.isfinite(p.hi):
        step = max(abs(p.hi) * 1e-6, 1e-9)
        vals += [p.hi + step, p.hi + 1.0, p.hi * 10 + 1.0, math.inf]
    if math.isfinite(p.lo):
        vals.append(-math.inf)
    return vals


def _assert_rejected(p, value):
    with pytest.raises(ParamError) as exc:
        p.coerce(value)
    assert p.name in str(exc.value), str(exc.value)
    # and through the public constructor, by the lower-case key
    with pytest.raises(ParamError) as exc:
        ControllerParams(**{p.key: value})
    assert p.name.lower() in str(exc.value).lower(), str(exc.value)


@pytest.mark.parametrize("p", FLOAT_ROWS, ids=ids(FLOAT_ROWS))
def test_float_rows_reject_out_of_range(p):
    vals = _out_of_range_values(p)
    assert vals, f"{p.name} has no finite bound"
    for v in vals:
        _assert_rejected(p, v)


@pytest.mark.parametrize("p", FLOAT_ROWS, ids=ids(FLOAT_ROWS))
def test_float_rows_reject_nan(p):
    _assert_rejected(p, math.nan)
    _assert_rejected(p, float("-nan"))


@pytest.mark.parametrize("p", FLOAT_ROWS, ids=ids(FLOAT_ROWS))
def test_float_rows_accept_inclusive_bounds(p):
    for v in (p.lo, p.hi, 0.5 * (p.lo + p.hi) if math.isfinite(p.lo + p.hi) else p.default):
        got = p.coerce(v)
        assert isinstance(got, float) and got == float(v)
    # an int is accepted and returned as float
    mid = int(min(max(math.ceil(p.lo), 0), p.hi)) if math.isfinite(p.lo) else int(min(p.hi, 0))
    if p.lo <= mid <= p.hi:
        got = p.coerce(mid)
        assert isinstance(got, float) and got == mid


@pytest.mark.parametrize("p", FLOAT_ROWS + INT_ROWS, ids=ids(FLOAT_ROWS + INT_ROWS))
@pytest.mark.parametrize("bad", ["3.0", None, True, False, [1.0], b"1"])
def test_numeric_rows_reject_non_numbers(p, bad):
    _assert_rejected(p, bad)


@pytest.mark.parametrize("p", INT_ROWS, ids=ids(INT_ROWS))
def test_int_rows(p):
    for bad in (0.5, p.lo + 0.5, p.hi - 0.25, math.nan, p.lo - 1, p.hi + 1, math.inf, -math.inf):
        _assert_rejected(p, bad)
    for ok in range(int(p.lo), int(p.hi) + 1):
        got = p.coerce(ok)
        assert got == ok and type(got) is int
        got = p.coerce(float(ok))  # 1.0 is an integer value
        assert got == ok and type(got) is int


@pytest.mark.parametrize("p", ENUM_ROWS, ids=ids(ENUM_ROWS))
def test_enum_rows(p):
    members = list(p.kind)
    for bad in ("nonsense", "", "bioinspired_x", 99, -1, max(m.value for m in members) + 1, 0.5, math.nan,
                True, None):
        _assert_rejected(p, bad)
    for m in members:
        assert p.coerce(m) is m
        assert p.coerce(m.name.lower()) is m
        assert p.coerce(m.name) is m
        assert p.coerce(int(m.value)) is m
        assert p.coerce(float(m.value)) is m


def test_enum_names_and_integers_through_from_mapping():
    p = ControllerParams.from_mapping({"virtual": "bioinspired", "yaw_mode": "cp_rate", "dynamic": 1,
                                       "sw_fn": "sat", "sh_disc": 1})
    assert p.virtual is VirtualLaw.BIOINSPIRED
    assert p.yaw_mode is YawMode.CP_RATE
    assert p.dynamic is DynamicLaw.BACKSTEPPING
    assert p.sw_fn is SwitchFn.SAT
    assert p.sh_disc is ShuntDisc.EULER
    p = ControllerParams.from_mapping({"virtual": 1, "yaw_mode": 0, "dynamic": "smc", "sh_disc": "exact",
                                       "sw_fn": "sgn"})
    assert p.virtual is VirtualLaw.BACKSTEPPING
    assert p.yaw_mode is YawMode.PRINTED
    assert p.dynamic is DynamicLaw.SMC
    assert p.sh_disc is ShuntDisc.EXACT
    assert p.sw_fn is SwitchFn.SGN


def test_names_short_unique_upper():
    names = [p.name for p in PARAM_TABLE]
    assert len(names) == len(set(names))
    for n in names:
        assert 1 <= len(n) <= 16, n
        assert n == n.upper() and n.isascii(), n
    keys = [p.key for p in PARAM_TABLE]
    assert len(keys) == len(set(keys))


@pytest.mark.parametrize("p", PARAM_TABLE, ids=ids(PARAM_TABLE))
def test_defaults_validate(p):
    got = p.coerce(p.default)
    assert got == p.default
    if p.kind is float or p.kind is int:
        assert p.lo <= p.default <= p.hi
    assert getattr(ControllerParams(), p.key) == p.default


def test_defaults_are_paper_values():
    # Sec. 5 of the paper / CONTROL_LAW.md: line scenario gains and hull
    p = ControllerParams()
    assert (p.k1, p.k2, p.k3, p.k) == (3.0, 3.0, 3.0, 3.0)
    assert (p.sh_a1, p.sh_b1, p.sh_d1, p.sh_b2, p.sh_d2, p.sh_b3, p.sh_d3) == (4.0, 6.0, 6.0, 5.0, 5.0, 5.0, 5.0)
    assert (p.smc_lam1, p.smc_eta1, p.smc_lam2, p.smc_eta2) == (1.0, 150.0, 1.3, 300.0)
    assert (p.mdl_m11, p.mdl_m22, p.mdl_m33) == (120e3, 217.9e3, 636e5)
    assert (p.mdl_d11, p.mdl_d22, p.mdl_d33) == (215e2, 117e3, 802e4)
    assert p.tau_u_max_n == math.inf and p.tau_r_max_nm == math.inf


def test_from_mapping_rejects_unknown_keys():
    with pytest.raises(ParamError) as exc:
        ControllerParams.from_mapping({"k1": 1.0, "not_a_param": 2.0})
    assert "not_a_param" in str(exc.value)
    with pytest.raises(ParamError):
        ControllerParams.from_mapping({"k 1": 1.0})
    with pytest.raises(ParamError):
        ControllerParams(bogus=1)


def test_from_mapping_empty_and_none_give_defaults():
    assert ControllerParams.from_mapping(None) == ControllerParams()
    assert ControllerParams.from_mapping({}) == ControllerParams()


def test_from_mapping_case_insensitive_keys():
    p = ControllerParams.from_mapping({"K1": 2.0, "Smc_Lam1": 0.5})
    assert p.k1 == 2.0 and p.smc_lam1 == 0.5


def test_replace_returns_validated_copy():
    p = ControllerParams()
    q = p.replace(k1=5.0, virtual="backstepping", vl_sign=-1)
    assert q is not p
    assert q.k1 == 5.0 and q.virtual is VirtualLaw.BACKSTEPPING and q.vl_sign == -1
    assert p.k1 == 3.0 and p.virtual is VirtualLaw.BIOINSPIRED and p.vl_sign == 1  # original untouched
    assert q != p
    assert q.replace(k1=3.0, virtual=0, vl_sign=1) == p
    for k in (set(p.as_dict()) - {"k1", "virtual", "vl_sign"}):
        assert getattr(q, k) == getattr(p, k)
    with pytest.raises(ParamError, match="K1"):
        p.replace(k1=-1.0)
    with pytest.raises(ParamError, match="SMC_ETA1"):
        p.replace(smc_eta1=math.nan)
    with pytest.raises(ParamError):
        p.replace(unknown_thing=1.0)
    # upper-case keys work too
    assert p.replace(K2=7.0).k2 == 7.0


def test_params_immutable():
    p = ControllerParams()
    with pytest.raises(AttributeError):
        p.k1 = 4.0
    assert p.k1 == 3.0


def test_as_plain_roundtrip():
    p = ControllerParams(virtual="backstepping", yaw_mode="cp_rate", k=1.5)
    plain = p.as_plain()
    assert plain["virtual"] == "backstepping" and plain["yaw_mode"] == "cp_rate"
    assert ControllerParams.from_mapping(plain) == p


def test_spec_lookup():
    assert spec("k1").name == "K1"
    assert spec("SMC_ETA2").key == "smc_eta2"
    with pytest.raises(ParamError, match="nope"):
        spec("nope")


def test_markdown_table_lists_every_row():
    md = markdown_table()
    lines = md.splitlines()
    assert len(lines) == 2 + len(PARAM_TABLE)
    assert lines[0].startswith("| name |")
    for p, line in zip(PARAM_TABLE, lines[2:]):
        assert line.startswith(f"| `{p.name}` |"), line
        assert p.description in line
        cells = [c.strip() for c in line.strip("|").split("|")]
        if p.kind is float or p.kind is int:
            assert cells[1] == p.kind.__name__
        else:
            assert cells[1] == "enum"
            for m in p.kind:
                assert m.name.lower() in cells[4]
    for p in PARAM_TABLE:
        assert md.count(f"`{p.name}`") == 1
