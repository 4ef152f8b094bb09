"""design --robust's search: the candidates are stable scaled gains with each dither
amplitude, all run on the same samples, and the answer beats the campaign's design on
fresh samples where it can."""

import pytest

from gyrocart.campaign import robust, runs, spec
from gyrocart.hil.fwparams import load_table
from gyrocart.model import linear
from gyrocart.model.cart import parse_cart
from repo_paths import FW_ELF, ROOT

# the default balance with a stiff gimbal gearhead and no friction compensation: the
# shipped gains leave a stick-slip limit cycle beyond the +-1 deg band; a stiffer tilt
# gain (K_phi) holds it inside (settling only: no rest criterion, which no gain meets
# without the compensation)
CAMPAIGN = """name = "stiff"
scenario = "balance"
runs = 3
seed = 2
[friction]
gimbal_coulomb = { dist = "uniform", low = 0.0055, high = 0.007 }
[compensation]
[criteria]
rest_after_s = -1.0
"""


def test_the_search_picks_stable_gains_that_pass_more(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(CAMPAIGN)
    table = load_table(FW_ELF)
    camp = spec.load_campaign(str(p), str(ROOT), table)
    cart = parse_cart(camp.cart_doc, camp.cart_path)
    grid = {"K_alpha": (-1.0, 1.0), "K_phi": (1.0, 1.7)}
    cands = robust.candidates(camp, cart, table, grid, dithers=())
    # K_alpha > 0 is the paper's unstable case: the linear loop is unstable, not a candidate
    g = dict(camp.gains_si)
    assert not linear.is_stable(cart, -g["K_alpha"], g["C_alpha"], 1.7 * g["K_phi"])
    assert [c[0] for c in cands] == ["campaign's", "K_phi x1.7"]
    seen = []

    def mapper(jobs):
        seen.extend((j["index"], j["scn_doc"]["firmware"]["params"]["k_phi"]) for j in jobs)
        return [runs.execute(j) for j in jobs]

    res = robust.design(camp, cart, table, 3, mapper, str(ROOT), str(FW_ELF), grid, dithers=())
    # every candidate on the same samples (0..2), then on fresh ones (3..5)
    k_phis = sorted({k for _, k in seen})
    for k in k_phis:
        assert sorted(i for i, kk in seen if kk == k) == [0, 1, 2, 3, 4, 5]
    assert res["best"] == 1
    assert res["stage2"][1]["rate"] > res["stage2"][0]["rate"]
    text = robust.format_result(res, 3)
    assert "K_phi x1.7 <- best" in text


def test_the_search_finds_the_dither_a_stiff_gearhead_needs(tmp_path):
    """The same gearhead, no compensation, and the scenario's rest criterion: no gain set
    comes to rest without a dither; the search's answer has one, and passes where the
    campaign's design fails."""
    p = tmp_path / "c.toml"
    p.write_text(CAMPAIGN.replace("rest_after_s = -1.0", "rest_after_s = 3.0"))
    table = load_table(FW_ELF)
    camp = spec.load_campaign(str(p), str(ROOT), table)
    cart = parse_cart(camp.cart_doc, camp.cart_path)
    grid = {"K_phi": (1.0, 1.7)}
    cands = robust.candidates(camp, cart, table, grid, dithers=(0.0, 0.2))
    assert [c[0] for c in cands] == ["campaign's", "dither 0.2", "K_phi x1.7", "K_phi x1.7 dither 0.2"]
    # the dither is in the firmware's raw parameters each candidate runs with
    assert [c[3]["dither"] for c in cands] == [0, 2492, 0, 2492]
    mapper = lambda jobs: [runs.execute(j) for j in jobs]
    res = robust.design(camp, cart, table, 3, mapper, str(ROOT), str(FW_ELF), grid, dithers=(0.0, 0.2))
    best = cands[res["best"]]
    assert best[2].dither == 0.2
    assert res["stage2"][res["best"]]["rate"] == 1.0 and res["stage2"][0]["rate"] == 0.0
    doc = robust.robust_campaign_doc(camp, best[1], best[2])
    assert doc["compensation"]["dither"] == 0.2 and doc["gains"]["K_phi"] == best[1]["K_phi"]


def test_design_robust_on_the_command_line(tmp_path, monkeypatch, capsys):
    """`gyrocart model design --robust CAMPAIGN`: the search on a LocalCluster, its answer
    (gains and dither) printed, written as a campaign that loads, and the command that sets
    it on the cart.  A smaller grid than the shipped one, to keep the test short."""
    import json
    from gyrocart import cli
    from gyrocart.tomlfile import read_toml
    monkeypatch.setattr(robust, "GRID", {"K_phi": (1.0, 1.7)})
    monkeypatch.setattr(robust, "DITHER_NM", (0.0, 0.2))
    p = tmp_path / "c.toml"
    p.write_text(CAMPAIGN.replace("rest_after_s = -1.0", "rest_after_s = 3.0"))
    out = tmp_path / "out"
    status = cli.main(["model", "design", "--robust", str(p), "--robust-runs", "2", "--workers", "1",
                       "--out", str(out), "--json"])
    got = json.loads(capsys.readouterr().out)
    assert status == 0 and got["method"] == "robust" and got["candidates"] == 4
    assert got["compensation"]["dither"] == 0.2 and got["fresh"]["rate"] == 1.0
    assert got["campaigns_own"]["rate"] == 0.0
    assert "--dither 0.2 --dither-ticks 10 --push" in got["push_command"]
    assert (out / "robust.txt").is_file()
    doc = read_toml(str(out / "robust-campaign.toml"), "campaign file")
    assert doc["compensation"]["dither"] == 0.2
    table = load_table(FW_ELF)
    again = spec.load_campaign(str(out / "robust-campaign.toml"), str(ROOT), table)
    assert again.fw_params["dither"] == 2492
    # the options of the search are for the search; campaign has no --robust of its own
    assert cli.main(["model", "design", "--workers", "2"]) == 2
    assert "--workers is for --robust CAMPAIGN" in capsys.readouterr().err
    assert cli.main(["model", "design", "--robust", str(p), "--method", "place"]) == 2
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        cli.main(["campaign", str(p), "--robust"])
    assert e.value.code == 2 and "unrecognized arguments: --robust" in capsys.readouterr().err
