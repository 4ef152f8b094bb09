import csv
import json

import pytest

from gyrocart.cli import main

GAINS = ["--K-alpha", "-0.2", "--C-alpha", "0.1", "--K-phi", "2.67"]


def _json(capsys, argv):
    assert main(argv) in (0, None)
    return json.loads(capsys.readouterr().out)


def test_analyze_json(capsys):
    r = _json(capsys, ["model", "analyze", "--json"] + GAINS)
    assert r["stable"] is True and len(r["poles"]) == 4
    assert r["kphi_window"][0] < 2.67 < r["kphi_window"][1]
    assert [c["eq"] for c in r["paper_conditions"]] == ["(29)", "(30)", "(31)", "(32)"]
    assert r["critical_turn_rate"]["positive"] > 0
    # unstable although the printed conditions hold: K_phi just above (32)
    r = _json(capsys, ["model", "analyze", "--json", "--K-alpha", "-0.2", "--C-alpha", "0.1", "--K-phi", "1.4"])
    assert r["paper_verdict"] is True and r["stable"] is False


def test_analyze_text(capsys):
    assert main(["model", "analyze"] + GAINS) in (0, None)
    out = capsys.readouterr().out
    assert "STABLE" in out and "(32)" in out and "window" in out


def test_design_json(capsys):
    r = _json(capsys, ["model", "design", "--json"])
    assert r["analysis"]["stable"]
    r = _json(capsys, ["model", "design", "--json", "--method", "place", "--poles=-60,-8,-6+3j,-6-3j", "--phidot-gain"])
    assert r["analysis"]["stable"]
    assert main(["model", "design", "--method", "place", "--poles", "x,y"]) == 2


def test_design_text_shows_requested_and_reached_poles(capsys):
    # the slow pole reached (-0.96) leaves the cart cycling: status 5 (the check)
    assert main(["model", "design", "--method", "place", "--poles=-20+25j,-20-25j,-15,-1"]) == 5
    out = capsys.readouterr().out
    asked = [l for l in out.splitlines() if l.startswith("requested poles:")]
    got = [l for l in out.splitlines() if l.startswith("reached poles:")]
    assert asked == ["requested poles: -20+25j, -20-25j, -15+0j, -1+0j"] and len(got) == 1
    assert "MISSED" in out


def test_simulate_outputs(tmp_path, capsys):
    out, png = tmp_path / "t.csv", tmp_path / "t.png"
    r = _json(capsys, ["model", "simulate", "--json", "--duration", "2", "--dt", "0.01",
                       "--out", str(out), "--png", str(png)] + GAINS)
    assert r["fell_at"] is None and abs(r["final_deg"]["phi"]) < 0.1
    rows = list(csv.reader(open(out)))
    assert rows[0][:3] == ["t_s", "phi_deg", "alpha_deg"] and len(rows) == 202
    assert float(rows[1][1]) == pytest.approx(2.0) and float(rows[1][2]) == pytest.approx(25.0)
    assert png.read_bytes()[:4] == b"\x89PNG"
    js = tmp_path / "t.json"
    _json(capsys, ["model", "simulate", "--json", "--duration", "1", "--dt", "0.01", "--out", str(js),
                   "--K-alpha", "0.2", "--C-alpha", "0.1", "--K-phi", "2.67"])
    d = json.load(open(js))
    assert d["units"]["phi"] == "deg" and len(d["t"]) == len(d["alpha"])


def test_figures_cli(tmp_path, capsys):
    r = _json(capsys, ["model", "figures", "--json", "--out", str(tmp_path)])
    assert sorted(r) == ["3", "4", "5", "6", "7"]
    for n in r:
        assert (tmp_path / ("figure%s.png" % n)).stat().st_size > 10000
    assert [x["fell_at"] is None for x in r["7"]["runs"]] == [True, True]
    assert [x["fell_at"] is None for x in r["6"]["runs"]] == [True, False]


def test_bad_usage(capsys):
    with pytest.raises(SystemExit) as ei:                  # refused by its type, at parsing
        main(["model", "simulate", "--duration", "-1"] + GAINS)
    assert ei.value.code == 2 and "--duration: must be at least" in capsys.readouterr().err
    assert main(["model", "simulate", "--duration", "0.01", "--dt", "0.1"] + GAINS) == 2
    assert "gyrocart: need 0 < --dt <= --duration" in capsys.readouterr().err


def test_non_finite(capsys):
    r = _json(capsys, ["model", "analyze", "--json", "--K-alpha", "0", "--C-alpha", "0.1", "--K-phi", "2.67"])
    assert r["equilibrium_paper"]["alpha"] is None        # (26) divides by K_alpha
    with pytest.raises(SystemExit) as ei:                  # argparse refuses it
        main(["model", "analyze", "--K-alpha", "nan", "--C-alpha", "0.1", "--K-phi", "1"])
    assert ei.value.code == 2 and "--K-alpha: must be finite" in capsys.readouterr().err
    from gyrocart.errors import UsageError
    from gyrocart.model.gains import Gains
    with pytest.raises(UsageError, match="K_phi"):
        Gains(-0.2, 0.1, float("inf"))


def test_simulate_plant(tmp_path, capsys):
    out = tmp_path / "p.csv"
    r = _json(capsys, ["model", "simulate", "--json", "--plant", "--sensors", "--duration", "0.5",
                       "--out", str(out)] + GAINS)
    assert r["fell_at"] is None
    rows = list(csv.reader(open(out)))
    assert rows[0][-3:] == ["Omega_rpm", "duty_gimbal", "i_gimbal"] and len(rows) == 502
    assert main(["model", "simulate", "--sensors"] + GAINS) == 2
