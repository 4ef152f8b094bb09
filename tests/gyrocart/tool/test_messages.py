"""What the tool says when a user is nearly right: suggestions for a name in the
wrong case or misspelt (set and backups), no false claim of rounding, which value
the firmware refused, and a no-op for a command with nothing to do."""


def one_line(err):
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1 and lines[0].startswith("gyrocart: "), err
    return lines[0]


def test_set_suggests_the_name_meant(gyrocart, device):
    d = device()
    status, _, err = gyrocart("--port", d.port, "set", "K_alpha=-0.05")
    assert status == 18 and "did you mean k_alpha?" in one_line(err)
    status, _, err = gyrocart("--port", d.port, "set", "k_alfa=-0.05")
    assert status == 18 and "did you mean k_alpha" in one_line(err)
    status, _, err = gyrocart("--port", d.port, "get", "Wheel_Arm")
    assert status == 18 and "did you mean wheel_arm?" in one_line(err)


def test_restore_suggests_the_name_meant(gyrocart, device, tmp_path):
    d = device()
    f = tmp_path / "b.toml"
    assert gyrocart("--port", d.port, "backup", f)[0] == 0
    f.write_text(f.read_text().replace("k_phi ", "k_phy ", 1))
    status, _, err = gyrocart("--port", d.port, "restore", f)
    assert status == 19 and "k_phy" in one_line(err) and "did you mean k_phi" in err


def test_set_claims_rounding_only_when_it_rounded(gyrocart, device):
    d = device()
    status, out, err = gyrocart("--port", d.port, "set", "k_phi=1/2")
    assert status == 0, err
    assert out.strip() == "k_phi = 0.5 duty/count"
    status, out, err = gyrocart("--port", d.port, "set", "k_phi=0.3")
    assert status == 0 and "0.3 rounded to the step 2^-12" in out


def test_a_refused_schedule_names_the_values(gyrocart, device):
    d = device()
    # two points, but point 1's speed (0) is below wheel_arm: the firmware's E_BAD_VALUE
    status, _, err = gyrocart("--port", d.port, "set", "sched_n=2")
    line = one_line(err)
    assert status == 16 and "E_BAD_VALUE" in line
    assert "sched_n = 2" in line and "gain schedule would be unusable" in line


def test_clear_fault_with_nothing_latched_is_a_no_op(gyrocart, device):
    d = device()
    status, out, err = gyrocart("--port", d.port, "clear-fault")
    assert status == 0 and out.strip() == "clear-fault: INIT (unchanged: no fault latched)", err
    status, out, err = gyrocart("--port", d.port, "disarm")
    assert status == 0 and out.strip() == "disarm: INIT (unchanged)", err
    # what the firmware answered, not the host's guess: CLEAR_FAULT was sent
    assert d.stop().count("clear_fault") == 1
