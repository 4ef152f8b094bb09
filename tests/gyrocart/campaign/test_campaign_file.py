"""Campaign files: what a good one gives, and one clear line for every bad entry."""

import math

import pytest

from gyrocart.campaign import samples, sampling, spec
from gyrocart.errors import InputFileError
from gyrocart.hil.fwparams import load_table
from gyrocart.model.cart import load_cart, SCALED_CART
from gyrocart.tomlfile import read_toml
from repo_paths import FW_ELF, ROOT

GOOD = """
name = "c"
scenario = "balance"
runs = 10
seed = 4
[cart]
"body.d1" = { dist = "uniform", low = 0.05, high = 0.1 }
"wheel.m_G" = 0.8
[sensors]
tilt_offset_deg = { dist = "normal", mean = 0.0, sd = 0.1 }
[friction]
gimbal_coulomb = { dist = "normal", sd = 0.0005, low = 0.0 }
[supply]
V_s = { dist = "uniform", low = 14.0, high = 16.8 }
[push]
force_n = { dist = "uniform", low = 0.0, high = 8.0 }
t = 3.0
[initial]
phi_deg = { dist = "uniform", low = -3.0, high = 3.0 }
[criteria]
settle_within_s = 6.0
"""


@pytest.fixture(scope="module")
def table():
    return load_table(FW_ELF)


def load(tmp_path, text, table, name="c.toml"):
    p = tmp_path / name
    p.write_text(text)
    return spec.load_campaign(str(p), str(ROOT), table)


def test_a_good_file_and_its_samples(tmp_path, table):
    c = load(tmp_path, GOOD, table)
    assert c.runs == 10 and c.seed == 4
    names = [p.name for p in c.params]
    assert names == ["cart.body.d1", "cart.wheel.m_G", "sensors.tilt_offset_deg", "friction.gimbal_coulomb",
                     "supply.V_s", "initial.phi_deg", "push.force_n"]
    assert [p.name for p in c.varied] == [n for n in names if n != "cart.wheel.m_G"]
    # the friction's mean is the nominal cart's value
    assert c.params[3].dist.a == load_cart().gimbal_motor.tau_c
    # the scenario's gains, converted with the nominal cart: the scenario's own raw values
    assert (c.fw_params["k_alpha"], c.fw_params["c_alpha"], c.fw_params["k_phi"]) == (-529, 1011, 8101)
    # ... and its [compensation] (the default: the observer at 160 Hz, limited to 0.2 N m, no
    # dither), as the scenario converts it, the observer's model the nominal cart's
    assert (c.fw_params["obs_hz"], c.fw_params["obs_max"], c.fw_params["dither"], c.fw_params["ff_coulomb"]) == \
        (160, 2492, 0, 0)
    assert (c.fw_params["obs_k5"], c.fw_params["obs_cm"], c.fw_params["obs_h"]) == (7231, 71, 3017)
    assert c.compensation.observer_hz == 160 and c.compensation.dither == 0
    seed = sampling.run_seed(c.seed, 3)
    v = sampling.draw(c.params, seed)
    assert v == sampling.draw(c.params, seed)            # the seed alone gives the values
    assert 0.05 <= v["cart.body.d1"] <= 0.1 and v["cart.wheel.m_G"] == 0.8
    assert v["friction.gimbal_coulomb"] >= 0.0
    scn_doc, cart_doc = samples.sample_docs(c, v, seed, 3)
    sdir = tmp_path / "s"
    scn = samples.load_sample(str(sdir), scn_doc, cart_doc, str(ROOT), table)
    cart = scn.make_cart()
    assert cart.d1 == v["cart.body.d1"] and cart.m_G == 0.8
    assert cart.tilt_offset == v["sensors.tilt_offset_deg"] * math.pi / 180
    assert cart.bridge.V_s == v["supply.V_s"]
    assert scn.initial["phi_deg"] == v["initial.phi_deg"] and scn.seed == seed
    assert scn.disturbances[-1] == {"t": 3.0, "duration": 0.05, "force_n": v["push.force_n"]}
    assert scn.criteria["settle_within_s"] == 6.0 and scn.criteria["max_phi_deg"] == 6.0
    assert scn.firmware["params"]["k_phi"] == 8101 and scn.firmware["params"]["obs_hz"] == 160
    assert scn.firmware["params"]["dither"] == 0
    assert "compensation" not in scn_doc          # the raw values only: not converted again


def test_the_campaigns_compensation_replaces_the_scenarios(tmp_path, table):
    from gyrocart.hil import gains as G
    from gyrocart.model.compensation import Compensation
    c = load(tmp_path, GOOD + "[compensation]\ncoulomb = 0.05\nwidth = 0.1\ndither = 0.1\ndither_ticks = 5\n",
             table)
    want = G.compensation_to_raw(load_cart(), Compensation(coulomb=0.05, width=0.1, dither=0.1, dither_ticks=5),
                                 table)
    assert {n: c.fw_params[n] for n in want} == want and want["ff_coulomb"] > 0 and want["dither_ticks"] == 5
    v = sampling.draw(c.params, 7)
    scn = samples.load_sample(str(tmp_path / "s"), *samples.sample_docs(c, v, 7, 0), str(ROOT), table)
    assert {n: scn.firmware["params"][n] for n in want} == want
    # an empty [compensation] is none (the Compensation defaults), as in a scenario
    c = load(tmp_path, GOOD + "[compensation]\n", table)
    assert (c.fw_params["dither"], c.fw_params["ff_coulomb"], c.fw_params["ff_viscous"]) == (0, 0, 0)


def test_rest_criteria_reach_the_runs(tmp_path, table):
    c = load(tmp_path, GOOD + "rest_after_s = 5.0\nrest_phi_deg = 0.2\n", table)
    scn = samples.load_sample(str(tmp_path / "s"), *samples.sample_docs(c, sampling.draw(c.params, 1), 1, 0),
                              str(ROOT), table)
    assert (scn.criteria["rest_after_s"], scn.criteria["rest_phi_deg"], scn.criteria["rest_alpha_deg"]) == \
        (5.0, 0.2, 1.0)


def test_a_value_the_scenario_overrides_is_not_varied(tmp_path, table):
    with pytest.raises(InputFileError) as e:
        load(tmp_path, 'name = "c"\nscenario = "balance_friction2x"\nruns = 3\n[friction]\n'
                       'gimbal_coulomb = { dist = "uniform", low = 0.002, high = 0.007 }\n', table)
    assert "c.toml: friction.gimbal_coulomb: the scenario's [cart_override] sets gimbal_motor.tau_c" in str(e.value)
    # what it does not override is varied, on the overridden plant
    c = load(tmp_path, 'name = "c"\nscenario = "balance_friction2x"\nruns = 3\n[cart]\n'
                       '"body.d1" = { dist = "normal", sd = 0.01 }\n', table)
    scn = samples.load_sample(str(tmp_path / "s"), *samples.sample_docs(c, sampling.draw(c.params, 1), 1, 0),
                              str(ROOT), table)
    assert scn.make_cart().gimbal_motor.tau_c == 7.0e-3


def test_seeds_differ_between_runs_and_campaigns():
    seeds = {sampling.run_seed(s, i) for s in (0, 1) for i in range(500)}
    assert len(seeds) == 1000 and all(0 <= x < 2 ** 63 for x in seeds)


def test_identified_cart_file_values_with_their_sd(tmp_path, table):
    text = open(SCALED_CART).read().replace("d1 = 0.080", "d1 = { value = 0.09, sd = 0.004 }")
    text = text.replace("tau_c = 3.5e-3", "tau_c = { value = 4e-3, sd = 5e-4 }", 1)
    (tmp_path / "ident.toml").write_text(text)
    c = load(tmp_path, 'name = "i"\nscenario = "balance"\nruns = 3\ncart_file = "ident.toml"\n'
                       '[cart]\n"body.d1" = { dist = "normal", sd = 0.01 }\n', table)
    d = {p.name: p.dist for p in c.params}
    # the campaign's own entry wins (its mean defaults to the identified value)
    assert d["cart.body.d1"] == spec.Dist("normal", 0.09, 0.01)
    assert d["cart.gimbal_motor.tau_c"] == spec.Dist("normal", 4e-3, 5e-4)
    assert c.cart_doc["body"]["d1"] == 0.09


BAD = [
    ("runs = 10\n", "c.toml: name: missing key"),
    ('name = "c"\nscenario = "nope"\nruns = 3\n', "c.toml: scenario: no such scenario: nope"),
    ('name = "c"\nscenario = "balance"\nruns = 0\n', "c.toml: runs: must be a whole number"),
    ('name = "c"\nscenario = "balance"\nruns = 3\nseed = -1\n', "c.toml: seed: must be a whole number"),
    ('name = "c"\nscenario = "balance"\nruns = 3\nwho = 1\n', "c.toml: who: unknown key"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.dx" = 1.0\n',
     "c.toml: cart.body.dx: no such number in a cart file"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\nd1 = 1.0\n', 'cart.d1: a cart value is named "section.key"'),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"tilt_encoder.cycles_per_rev" = 900\n',
     "cart.tilt_encoder.cycles_per_rev: a whole count"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.d1" = { dist = "beta" }\n',
     'c.toml: cart.body.d1.dist: must be "normal" or "uniform"'),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.d1" = { dist = "uniform", low = 0.2, high = 0.1 }\n',
     "cart.body.d1.high: must be above low"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.d1" = { dist = "normal", sd = 0 }\n',
     "cart.body.d1.sd: must be positive"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.d1" = { dist = "normal", sd = 0.1, mu = 1 }\n',
     "cart.body.d1.mu: unknown key for a normal distribution"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.d1" = { dist = "uniform", low = 0.1 }\n',
     "cart.body.d1.high: missing key"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.d1" = "x"\n', "cart.body.d1: must be a number"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[friction]\ngimbal_stiction = 1.0\n',
     "friction.gimbal_stiction: unknown key"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[push]\nforce_n = 3.0\n', "c.toml: push.t: missing key"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[initial]\nphi = 3.0\n', "initial.phi: unknown key"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[criteria]\nsettle_within = 3.0\n',
     "criteria.settle_within: unknown key"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[criteria]\nfinal_state = "upright"\n',
     "criteria.final_state: must be one of"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[gains]\nK_alpha = -0.1\n', "c.toml: gains.C_alpha: missing key"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[gains]\nmethod = "pid"\n', "gains.method: must be one of"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[gains]\nK_alpha = -0.1\nC_alpha = 0.05\nK_phi = 1e6\n',
     "gains.K_phi"),
    ('name = "c"\nscenario = "balance"\nruns = 3\ncart_file = "none.toml"\n', "cart_file: no such cart file"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[compensation]\nstiction = 0.1\n',
     "c.toml: compensation.stiction: unknown key"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[compensation]\ndither = -0.1\n', "c.toml: compensation.dither: must not be negative"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[compensation]\ndither = 50.0\n',
     "c.toml: compensation.dither: 50 is"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[compensation]\ndither_ticks = 0\n',
     "c.toml: compensation: dither_ticks must be a whole number >= 1"),
    ('name = "c"\nscenario = "balance"\nruns = 3\ncompensation = 1\n', "c.toml: compensation: must be a table"),
    # the nominal sample must be a cart: a mass of the wrong sign
    ('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.m_B" = -1.0\n',
     "the nominal sample: cart.toml: body.m_B: must be positive"),
    ('name = "c"\nscenario = "balance"\nruns = 3\n[initial]\nphi_deg = 80.0\n',
     "the nominal sample: scenario.toml: initial.phi_deg"),
    ("name = [\n", "c.toml: not valid TOML"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[m for _, m in BAD])
def test_bad_entries_get_one_line(tmp_path, table, text, message):
    with pytest.raises(InputFileError) as e:
        load(tmp_path, text, table)
    msg = str(e.value)
    assert message in msg and "\n" not in msg, msg


def test_the_command_line_says_it_in_one_line(tmp_path, capsys):
    from gyrocart import cli
    p = tmp_path / "c.toml"
    p.write_text('name = "c"\nscenario = "balance"\nruns = 3\n[cart]\n"body.dx" = 1.0\n')
    status = cli.main(["campaign", str(p), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert status == 3 and "\n" not in err and err.startswith("gyrocart: ")
    assert "cart.body.dx: no such number in a cart file" in err
    assert not (tmp_path / "out").exists()          # nothing written for a bad file


def test_identified_pm_must_be_value_and_sd(tmp_path, table):
    text = open(SCALED_CART).read().replace("d1 = 0.080", "d1 = { value = 0.09, pm = 0.004 }")
    (tmp_path / "ident.toml").write_text(text)
    with pytest.raises(InputFileError) as e:
        load(tmp_path, 'name = "i"\nscenario = "balance"\nruns = 3\ncart_file = "ident.toml"\n', table)
    assert "ident.toml: body.d1: a value with its +- is { value = V, sd = S }" in str(e.value)


def test_the_shipped_campaigns_load(table):
    files = sorted((ROOT / "campaigns").glob("*.toml"))
    assert files
    for f in files:
        c = spec.load_campaign(str(f), str(ROOT), table)
        assert c.varied and c.runs >= 1


def test_an_identified_count_is_refused(tmp_path, table):
    text = open(SCALED_CART).read().replace("cycles_per_rev = 1800", "cycles_per_rev = { value = 1800, sd = 2 }")
    (tmp_path / "ident.toml").write_text(text)
    with pytest.raises(InputFileError) as e:
        load(tmp_path, 'name = "i"\nscenario = "balance"\nruns = 3\ncart_file = "ident.toml"\n', table)
    assert "ident.toml: cart.tilt_encoder.cycles_per_rev: a whole count" in str(e.value)
