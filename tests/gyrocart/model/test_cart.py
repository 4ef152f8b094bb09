import math

import pytest

from cartdocs import scaled_doc
from gyrocart.errors import InputFileError
from gyrocart.model.cart import load_cart, parse_cart


def test_scaled_cart_values():
    c = load_cart()
    assert c.m_B + c.m_C + c.m_G + c.m_L == pytest.approx(4.95)
    r, h = 0.075 / 2, 0.025
    assert c.I_G33_wheel == pytest.approx(0.5 * 0.75 * r * r)
    assert c.I_G11 == pytest.approx(0.75 * (3 * r * r + h * h) / 12)
    assert c.d2 == 0.065 and c.d1 == 0.080
    assert c.Omega == pytest.approx(5000 * 2 * math.pi / 60)
    assert c.configuration == "single" and c.psidot == 0.0
    assert c.k["k7"] == pytest.approx(0.080 * 3.75 + 0.065 * 1.2)


def test_every_assumed_value_is_marked():
    text = open(load_cart().source).read()
    for key in ("m_B = 3.75", "I_B11 = 0.012", "m_C = 0.45", "I_C11 = 7.0e-4", "d1 = 0.080"):
        line = [l for l in text.splitlines() if l.startswith(key)][0]
        assert "ASSUMED" in line


def _err(doc, *needles):
    with pytest.raises(InputFileError) as ei:
        parse_cart(doc, "bad.toml")
    msg = str(ei.value)
    assert "\n" not in msg and msg.startswith("bad.toml: ")
    for n in needles:
        assert n in msg
    return msg


def test_unknown_key():
    d = scaled_doc(); d["body"]["m_X"] = 1.0
    _err(d, "body.m_X", "unknown")
    d = scaled_doc(); d["colour"] = "red"
    _err(d, "colour", "unknown")


def test_missing_key_and_section():
    d = scaled_doc(); del d["cage"]["I_C22"]
    _err(d, "cage.I_C22", "missing")
    d = scaled_doc(); del d["tachometer"]
    _err(d, "tachometer", "missing")


def test_negative_mass_and_inertia():
    d = scaled_doc(); d["wheel"]["m_G"] = -0.1
    _err(d, "wheel.m_G", "negative")
    d = scaled_doc(); d["body"]["I_B22"] = -1e-3
    _err(d, "body.I_B22", "negative")
    d = scaled_doc(); d["load"]["I_L11"] = -1.0
    _err(d, "load.I_L11", "negative")


def test_physical_ranges():
    d = scaled_doc(); d["wheel"]["Omega_rpm"] = 0.0
    _err(d, "wheel.Omega_rpm", "must not be 0")
    d = scaled_doc(); d["track"]["gamma"] = 3.0
    _err(d, "track.gamma", "range a cart can have")
    d = scaled_doc(); d["body"]["m_B"] = 1e308
    _err(d, "body.m_B", "range a cart can have")
    d = scaled_doc(); d["gimbal_motor"]["R"] = 1e300
    _err(d, "gimbal_motor.R", "range a cart can have")
    d = scaled_doc(); d["wheel"]["Omega_rpm"] = -5000.0      # the other way round: a cart
    parse_cart(d, "reversed.toml")


def test_a_design_without_solution_is_one_line():
    """... and the cart file's problem (InputFileError, exit status 3), not a usage error."""
    from gyrocart.errors import InputFileError
    from gyrocart.model.design import lqr
    cart = parse_cart(scaled_doc(), "c.toml").with_(m_B=1e10)   # past the file check
    with pytest.raises(InputFileError, match="no solution for this cart"):
        lqr(cart, use_phidot=True)


def test_inertias_no_rigid_body_has():
    d = scaled_doc(); d["body"]["I_B11"] = 0.2          # > I_B22 + I_B33
    _err(d, "body.I_B11", "no rigid body")
    d = scaled_doc(); d["cage"]["I_C33"] = 2e-3          # > I_C11 + I_C22 = 1.4e-3
    _err(d, "cage.I_C33", "no rigid body")
    d = scaled_doc(); d["wheel"]["I_G33"] = 3 * d["wheel"]["I_G11"]   # a wheel: I_G33 <= 2 I_G11
    _err(d, "wheel.I_G33", "no rigid body")


def test_bad_values():
    d = scaled_doc(); d["configuration"] = "triple"
    _err(d, "configuration")
    d = scaled_doc(); d["g"] = "9.81"
    _err(d, "g", "number")
    d = scaled_doc(); d["tilt_encoder"]["cycles_per_rev"] = 1800.5
    _err(d, "tilt_encoder.cycles_per_rev")
    d = scaled_doc(); d["load"]["d_l"] = 0.1; d["load"]["phi_l"] = 0.2
    _err(d, "load", "not both")
    d = scaled_doc(); d["track"] = dict(kind="curve", r=0.1, d_w=0.3, speed=1.0, gamma=0.0)
    _err(d, "track.d_w")


def test_load_polar_and_curve():
    d = scaled_doc()
    d["load"] = dict(m_L=1.0, I_L11=0.01, I_L22=0.01, I_L33=0.01, d_l=0.1, phi_l=0.3)
    d["track"] = dict(kind="curve", r=-2.0, d_w=0.3, speed=1.0, gamma=0.0)
    c = parse_cart(d, "x.toml")
    assert c.d_l == pytest.approx(0.1) and c.phi_l == pytest.approx(0.3)
    assert c.y_l == pytest.approx(-0.1 * math.sin(0.3))
    h = 2.0 - 0.5 * math.sqrt(16 - 0.09)
    assert c.h == pytest.approx(h)
    assert c.psidot == pytest.approx(-0.5)            # r < 0: right turn
    assert c.sigma == pytest.approx(1.0 * (2.0 - h) / 2.0)
    assert c.sigma == pytest.approx(abs(c.psidot) * (2.0 - h))


def test_file_errors(tmp_path):
    with pytest.raises(InputFileError, match="no such cart file"):
        load_cart(tmp_path / "none.toml")
    p = tmp_path / "broken.toml"
    p.write_text("g = = 1\n")
    with pytest.raises(InputFileError, match="broken.toml: not valid TOML"):
        load_cart(p)


def test_cli_one_line_error(tmp_path, capsys):
    from gyrocart.cli import main
    text = open(load_cart().source).read().replace("m_C = 0.45", "m_C = -0.45")
    p = tmp_path / "neg.toml"
    p.write_text(text)
    rc = main(["model", "analyze", "--cart", str(p), "--K-alpha", "-0.2", "--C-alpha", "0.1", "--K-phi", "2.7"])
    err = capsys.readouterr().err
    assert rc == 3
    assert err.count("\n") == 1 and "neg.toml" in err and "cage.m_C" in err
