"""`gyrocart identify` end to end on a recording made from the model (no cart: the
--from-recording path): the cart file it writes is a cart file, holds the identified
values (near the truth) with their +- and experiment instead of ASSUMED, says which
values it could not determine, keeps every other line of the prior; and a user's
mistakes end in one line with the table's exit status, nothing written."""

import math
import re

import pytest

import randcart
import synth
from gyrocart import cli, exits
from gyrocart.identify import cli as icli
from gyrocart.model.cart import load_cart


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec")
    text, truth = randcart.draw(21)
    ptext, prior = randcart.prior_for(text)
    (d / "prior.toml").write_text(ptext)
    segs = synth.gimbal_segments(truth.with_(gimbal_offset=-0.02), noise_counts=0.3, seed=3)
    fw = synth.flywheel_recording(truth, noise_counts=0.3, seed=4, offset_counts=321)
    icli.save_recording(str(d / "rec.npz"), dict(gimbal=segs, flywheel=fw))
    return d, truth, ptext


def test_identify_writes_the_cart_file(gyrocart, recorded, tmp_path):
    d, truth, ptext = recorded
    out, plots = tmp_path / "identified.toml", tmp_path / "plots"
    status, stdout, err = gyrocart("identify", "--from-recording", d / "rec.npz", "--prior",
                                   d / "prior.toml", "--out", out, "--plot", plots)
    assert status == 0, err
    cart = load_cart(str(out))
    assert math.isclose(cart.k["k5"], truth.k["k5"], rel_tol=0.05)
    assert math.isclose(cart.I_G33, truth.I_G33, rel_tol=0.05)
    assert math.isclose(cart.gimbal_motor.K_t, truth.gimbal_motor.K_t, rel_tol=0.05)
    assert math.isclose(cart.wheel_motor.K_e, truth.wheel_motor.K_e, rel_tol=0.05)
    assert math.isclose(cart.gimbal_motor.tau_c, truth.gimbal_motor.tau_c, rel_tol=0.15)
    assert math.isclose(cart.wheel_motor.b_m, truth.wheel_motor.b_m, rel_tol=0.15)
    text = out.read_text()
    lines = {re.match(r"\s*(\w+)\s*=", l).group(1) + "@" + str(i): l
             for i, l in enumerate(text.splitlines()) if re.match(r"\s*\w+\s*=", l)}
    fitted = [l for l in lines.values() if "from the gimbal experiment" in l or
              "from the flywheel experiment" in l]
    assert len(fitted) == 10, fitted          # I_C22, 4 gimbal motor, I_G33, 4 wheel motor
    assert all("+-" in l and "ASSUMED" not in l for l in fitted), fitted
    kept = [l for l in lines.values() if "not determined by identify" in l]
    assert {l.split("=")[0].strip() for l in kept} == {"b_m", "J_m", "omega_c"}, kept
    # every line of the prior that identify does not touch is there as it was
    touched = {l.split("=")[0].strip() for l in fitted + kept}
    for l in ptext.splitlines():
        m = re.match(r"\s*(\w+)\s*=", l)
        if m and m.group(1) not in touched | {"I_G11", "I_C11", "I_C33"}:
            assert l in text, l
    assert (plots / "gimbal.png").stat().st_size > 10000
    assert (plots / "flywheel.png").stat().st_size > 10000
    assert "written to" in stdout


def run(capsys, *argv):
    """(status, stdout, the one error line) of `gyrocart ARGV` in this process."""
    capsys.readouterr()
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1 and lines[0].startswith("gyrocart: "), err
    return status, out, lines[0]


@pytest.mark.parametrize("argv, status, words", [
    (["--experiment", "wheel"], exits.USAGE, "--experiment"),
    (["--from-recording", "{tmp}/missing.npz"], exits.INPUT_FILE, "no such recording"),
    (["--from-recording", "{tmp}/junk.npz"], exits.INPUT_FILE, "not a recording"),
    (["--from-recording", "{rec}", "--out", "{tmp}/no/such/dir/x.toml"], exits.OUTPUT_FILE, "--out"),
    (["--from-recording", "{rec}", "--prior", "{tmp}/junk.npz"], exits.INPUT_FILE, "junk.npz"),
    ([], exits.USAGE, "port"),
])
def test_mistakes_are_one_line(capsys, recorded, tmp_path, argv, status, words):
    (tmp_path / "junk.npz").write_text("not numpy\n")
    argv = [a.format(tmp=tmp_path, rec=recorded[0] / "rec.npz") for a in argv]
    got, _, line = run(capsys, "identify", "--out", tmp_path / "out.toml", *argv) \
        if "--out" not in argv else run(capsys, "identify", *argv)
    assert got == status and words in line, line
    assert not (tmp_path / "out.toml").exists()


def test_identify_body_from_a_recording(gyrocart, tmp_path):
    """The body experiment's recording (model data): the file gets body.I_B11 and body.d1
    with +- and "from the body experiment", m_B kept or moved and said so; J and k7 as identified
    (near the truth); the plot is written."""
    import synth_body
    text, truth = randcart.draw(22)
    ship = load_cart()
    ptext = randcart.set_values(text, {("body", "I_B11"): ship.I_B11, ("body", "d1"): ship.d1,
                                       ("body", "m_B"): ship.m_B})
    (tmp_path / "prior.toml").write_text(ptext)
    segs = synth_body.body_segments(truth, noise_counts=0.3, seed=6, steps=(60, 0, -60, 0, 60, 0))
    icli.save_recording(str(tmp_path / "rec.npz"), dict(body=segs))
    out, plots = tmp_path / "identified.toml", tmp_path / "plots"
    status, stdout, err = gyrocart("identify", "--from-recording", tmp_path / "rec.npz", "--prior",
                                   tmp_path / "prior.toml", "--out", out, "--plot", plots,
                                   "--experiment", "body")
    assert status == 0, err
    cart = load_cart(str(out))
    assert math.isclose(cart.k["J"], truth.k["J"], rel_tol=0.05)
    assert math.isclose(cart.k["k7"], truth.k["k7"], rel_tol=0.05)
    text = out.read_text()
    fitted = [l for l in text.splitlines() if "from the body experiment" in l]
    assert sorted(l.split("=")[0].strip() for l in fitted) == ["I_B11", "d1"], fitted
    assert all("+-" in l and "ASSUMED" not in l for l in fitted), fitted
    # m_B is not seen: kept, or moved where the prior's would leave I_B11 negative
    assert re.search(r"\nm_B = [^\n]*(not determined by identify|ASSUMED, moved from)", text)
    assert (plots / "body.png").stat().st_size > 10000


def test_body_with_others_on_the_cart_is_one_line(capsys, tmp_path):
    status, _, line = run(capsys, "identify", "--port", "/dev/null", "--experiment", "flywheel,body",
                          "--out", tmp_path / "out.toml")
    assert status == exits.USAGE and "body runs on its own" in line, line
