"""Input files a user can get wrong: values that are not finite, files without
end, binary files.  One line, exits.INPUT_FILE, before the cart is asked."""

import pytest

from gyrocart import exits
from gyrocart.device.errors import ParameterError
from gyrocart.device.params import ParamInfo

from one_line import run as run_one_line

BACKUP = '[firmware]\nfw_version = "v1"\nparam_count = 2\n[params]\nk_phi = 1.5\n'


def run(capsys, *argv):
    status, _, line = run_one_line(capsys, *argv)
    return status, line


@pytest.mark.parametrize("line", ["k_alpha = inf", "m2 = -inf", "k_alpha = 1e400", "m2 = nan"])
def test_restore_refuses_values_that_are_not_finite(capsys, tmp_path, line):
    f = tmp_path / "b.toml"
    f.write_text(BACKUP + line + "\n")
    # the port does not exist: the file is refused before it would be opened
    status, err = run(capsys, "--port", tmp_path / "ttyNOPE", "restore", f)
    assert status == exits.INPUT_FILE and "not a finite number" in err and line.split()[0] in err


def test_restore_of_an_endless_file_is_capped(capsys, tmp_path):
    status, err = run(capsys, "--port", tmp_path / "ttyNOPE", "restore", "/dev/zero")
    assert status == exits.INPUT_FILE and "more than" in err


def test_restore_of_a_binary_file(capsys, tmp_path):
    f = tmp_path / "b.toml"
    f.write_bytes(b"\xff\xfe\x00k = 1\n")
    status, err = run(capsys, "--port", tmp_path / "ttyNOPE", "restore", f)
    assert status == exits.INPUT_FILE and "UTF-8" in err


@pytest.mark.parametrize("what", [("model", "analyze", "--K-alpha", "-0.1", "--C-alpha", "0.05",
                                   "--K-phi", "3", "--cart"), ("sim",)])
def test_cart_and_scenario_files_are_capped_too(capsys, what):
    status, err = run(capsys, *what, "/dev/zero")
    assert status == exits.INPUT_FILE and "more than" in err


@pytest.mark.parametrize("value", [float("inf"), float("-inf"), float("nan")])
def test_a_value_that_is_not_finite_is_a_parameter_error(value):
    p = ParamInfo(id=0, name="k_phi", type=3, q=8, min=-32768, max=32767, default=0, unit="")
    with pytest.raises(ParameterError, match="k_phi"):
        p.to_raw(value)
