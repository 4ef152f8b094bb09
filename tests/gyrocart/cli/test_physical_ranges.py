"""Values no cart can have, typed by a user into a cart file, a scenario or an
option: one clear line and exits.INPUT_FILE / USAGE, never numpy's traceback
or a RuntimeWarning printed before a nonsense answer."""

import pytest

from gyrocart import cli, exits
from gyrocart.model.cart import SCALED_CART

from one_line import run as run_one_line
from repo_paths import FW_ELF

GAINS = ["--K-alpha", "-0.1", "--C-alpha", "0.05", "--K-phi", "3"]


def cart_with(tmp_path, old, new):
    text = open(SCALED_CART).read()
    assert old in text
    p = tmp_path / "cart.toml"
    p.write_text(text.replace(old, new, 1))
    return p


def run(capsys, *argv):
    status, _, line = run_one_line(capsys, *argv)
    return status, line


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize("old, new, command, key", [
    ("m_B = 3.75 ", "m_B = 1e10 ", ["model", "design"], "body.m_B"),
    ("m_B = 3.75 ", "m_B = 1e308 ", ["model", "analyze"] + GAINS, "body.m_B"),
    ("Omega_rpm = 5000.0 ", "Omega_rpm = 0.0 ", ["model", "analyze"] + GAINS, "wheel.Omega_rpm"),
    ("gamma = 0.0 ", "gamma = 3.0 ", ["model", "analyze"] + GAINS, "track.gamma"),
])
def test_cart_values_no_cart_has(capsys, tmp_path, old, new, command, key):
    status, err = run(capsys, *command, "--cart", cart_with(tmp_path, old, new))
    assert status == exits.INPUT_FILE and key in err


def test_sim_seed_option(capsys):
    status, err = run(capsys, "sim", "balance", "--elf", FW_ELF, "--seed", "-1")
    assert status == exits.USAGE and "--seed" in err and "0 .. 2^63-1" in err


def test_sim_seed_in_the_scenario(capsys, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('name = "s"\nduration = 0.5\nseed = -1\n[initial]\nphi_deg = 2.0\nalpha_deg = 0.0\n')
    status, err = run(capsys, "sim", f, "--elf", FW_ELF)
    assert status == exits.INPUT_FILE and "seed" in err


@pytest.mark.parametrize("argv", [
    ["model", "analyze", "--K-alpha", "-1e300", "--C-alpha", "0.05", "--K-phi", "3"],
    ["model", "speeds", "--K-alpha", "-0.1", "--C-alpha", "1e300", "--K-phi", "3"],
    ["model", "analyze", "--psidot", "1e300"] + GAINS,
    ["model", "simulate", "--phi0", "1e300"] + GAINS,
    ["model", "design", "--max-phi", "1e-300"],
    ["model", "design", "--max-torque", "1e300"],
])
def test_option_values_no_cart_has(capsys, argv):
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    err = capsys.readouterr().err
    assert e.value.code == exits.USAGE and "Traceback" not in err
    assert "range a cart can have" in err or "at least 1e-06" in err


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_the_largest_values_allowed_give_an_answer(capsys):
    status = cli.main(["model", "analyze", "--K-alpha", "-1e6", "--C-alpha", "1e6", "--K-phi", "1e6",
                       "--psidot", "1e6", "--json"])
    assert status == 0


@pytest.mark.parametrize("argv", [
    ["sim", "--pty", "--speed", "inf"],
    ["sim", "--pty", "--speed", "nan"],
    ["sim", "--pty", "--speed", "0"],
    ["sim", "--speed", "-1"],
    ["sim", "--duration", "inf"],
    ["sim", "--duration", "nan"],
    ["sim", "--duration", "0"],
])
def test_sim_pace_and_duration_are_checked_before_the_run(capsys, argv):
    """--speed inf used to start a pty sim paced at no speed at all; every refusal is
    argparse's one line, before a harness is started."""
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    err = capsys.readouterr().err
    assert e.value.code == exits.USAGE and "Traceback" not in err
    assert "--speed" in err or "--duration" in err
