"""campaign --robust's search: the candidates are stable scaled gains, all run on the same
samples, and the answer beats the campaign's gains on fresh samples where it can."""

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
    cands = robust.candidates(camp, cart, table, grid)
    # K_alpha > 0 is the paper's unstable case: the linear loop is unstable, not a candidate
    g = dict(camp.gains_si)
    assert not linear.is_stable(cart, -g["K_alpha"], g["C_alpha"], 1.7 * g["K_phi"])
    assert [c[0] for c in cands] == ["campaign's", "K_phi x1.7"]
    seen = []

    def mapper(jobs):
        seen.extend((j["index"], j["scn_doc"]["firmware"]["params"]["k_phi"]) for j in jobs)
        return [runs.execute(j) for j in jobs]

    res = robust.design(camp, cart, table, 3, mapper, str(ROOT), str(FW_ELF), grid)
    # every candidate on the same samples (0..2), then on fresh ones (3..5)
    k_phis = sorted({k for _, k in seen})
    for k in k_phis:
        assert sorted(i for i, kk in seen if kk == k) == [0, 1, 2, 3, 4, 5]
    assert res["best"] == 1
    assert res["stage2"][1]["rate"] > res["stage2"][0]["rate"]
    text = robust.format_result(res, 3)
    assert "K_phi x1.7 <- best" in text
