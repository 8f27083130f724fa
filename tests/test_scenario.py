"""Scenario files: every number explicit, overrides by --set, clear errors."""

import math

import pytest

from autopilot.control import DynamicLaw, VirtualLaw, YawMode
from autopilot.control.params import PARAM_TABLE
from sitl_plant.scenario import ScenarioError, build, builtin_names, load_document, resolve


def test_builtins_resolve_with_every_parameter_explicit():
    assert {"paper-line", "paper-circle"} <= set(builtin_names())
    for name in ("paper-line", "paper-circle"):
        doc = load_document(name)
        assert {p.key for p in PARAM_TABLE} == set(doc["controller"]), "controller table must list every parameter"
        for preset in ("paper", "practical"):
            scn = resolve(name, preset)
            assert len(scn.followers) == 2


def test_paper_gains_as_in_section_5():
    line = resolve("paper-line", "paper").controller
    assert (line.k1, line.k2, line.k, line.k3, line.sh_a1, line.sh_b1, line.sh_b2, line.sh_b3) == (3, 3, 3, 3, 4, 6, 5, 5)
    assert (line.smc_lam1, line.smc_eta1, line.smc_lam2, line.smc_eta2) == (1, 150, 1.3, 300)
    circ = resolve("paper-circle", "paper").controller
    assert (circ.k1, circ.k3, circ.sh_a1, circ.sh_b1, circ.sh_b2, circ.smc_lam1, circ.smc_eta1) == (1, 1, 8, 10, 6, 1.6, 200)
    assert math.isinf(line.tau_u_max_n) and math.isinf(line.tau_r_max_nm)


def test_set_overrides():
    scn = resolve("paper-line", None, ["control.rate_hz=50", "physics.step_s=0.01",
                                       "controller.virtual=backstepping", "controller.dynamic=backstepping",
                                       "followers.3.x_m=7.5", "leader.speed_ms=3"])
    assert scn.control_rate_hz == 50 and scn.physics_per_tick == 2
    assert scn.controller.virtual == VirtualLaw.BACKSTEPPING and scn.controller.dynamic == DynamicLaw.BACKSTEPPING
    assert [f.initial.x_m for f in scn.followers] == [0.1, 7.5]
    assert scn.leader_path.speed_ms == 3
    assert resolve("paper-line", "practical").controller.yaw_mode == YawMode.CP_RATE


@pytest.mark.parametrize("sets, needle", [
    (["controller.k1=-1"], "K1"),
    (["controller.virtual=magic"], "VIRTUAL"),
    (["controller.nope=1"], "unknown field"),
    (["control.rate_hz=33"], "whole multiple"),
    (["followers.9.x_m=1"], "no follower with id 9"),
    (["physics.step_s=nan"], "physics.step_s"),
    (["leader.path=spiral"], "leader.path"),
    (["duration_s=-1"], "duration_s"),
    (["rate_hz"], "key=value"),
])
def test_bad_overrides_name_the_field(sets, needle):
    with pytest.raises(ScenarioError, match=needle):
        resolve("paper-line", None, sets)


def test_missing_parameter_is_an_error(tmp_path):
    text = (load_document.__globals__["resources"].files("sitl_plant") / "scenarios" / "paper-line.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text("\n".join(l for l in text.splitlines() if not l.startswith("smc_kv")))
    with pytest.raises(ScenarioError, match="smc_kv"):
        resolve(str(bad))
    with pytest.raises(ScenarioError, match="unknown scenario"):
        resolve("no-such-scenario")
    with pytest.raises(ScenarioError, match="preset"):
        resolve("paper-line", "fast")


def test_environment_tables_explicit_and_validated(tmp_path):
    with pytest.raises(ScenarioError, match="environment.waves.hs_m"):
        resolve("paper-line", None, ["environment.waves.hs_m=-1"])
    with pytest.raises(ScenarioError, match="vessel.beam_m"):
        resolve("paper-line", None, ["vessel.beam_m=0"])
    text = (load_document.__globals__["resources"].files("sitl_plant") / "scenarios" / "paper-line.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("gust_std_ms = 0.0", ""))
    with pytest.raises(ScenarioError, match="gust_std_ms"):
        resolve(str(bad))
    scn = resolve("paper-line", "practical")
    assert not any(scn.environment[k]["enabled"] for k in ("waves", "wind", "current"))


@pytest.mark.parametrize("sec", ["waves", "wind"])
def test_load_rate_explicit_and_on_physics_step_boundaries(sec):
    """[environment.*] load_rate_hz: its knots must fall on physics steps (sampling.py); 0 = every call."""
    assert resolve("sea-state").environment[sec]["load_rate_hz"] == 10.0
    assert resolve("sea-state", None, [f"environment.{sec}.load_rate_hz=0"]).environment[sec]["load_rate_hz"] == 0.0
    assert resolve("sea-state", None, [f"environment.{sec}.load_rate_hz=25"]).loads()  # 4 steps of 0.01 s
    with pytest.raises(ScenarioError, match=f"environment.{sec}.load_rate_hz: 1/30 s must be a whole multiple"):
        resolve("sea-state", None, [f"environment.{sec}.load_rate_hz=30"])
    with pytest.raises(ScenarioError, match=f"environment.{sec}.load_rate_hz"):
        resolve("sea-state", None, [f"environment.{sec}.load_rate_hz=-1"])
    doc = load_document("sea-state")
    doc.pop("presets", None)
    del doc["environment"][sec]["load_rate_hz"]
    with pytest.raises(ScenarioError, match="load_rate_hz"):
        build(doc)


def test_scenario_practical_presets_match_the_autopilot_defaults():
    """The autopilot flies PRACTICAL_DEFAULTS; the scenarios' practical presets must say the same."""
    from autopilot.param_store import ParamStore

    store = ParamStore(None)
    for name in ("paper-line", "paper-circle"):
        prac = resolve(name, "practical").controller
        for key in ("yaw_mode", "sw_fn", "dist_ff", "ff_mode", "cp_offset_m", "k_per_d", "deriv_tau_s", "smc_lam1", "smc_eta1", "smc_phi1",
                    "u_ref_min_ms", "u_ref_max_ms", "yr_max", "yr_lam", "yr_eta", "yr_phi", "tau_u_max_n",
                    "tau_r_max_nm"):
            assert getattr(prac, key) == store.get(key), (name, key)
