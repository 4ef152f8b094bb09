"""gyrocart.hil.fwparams decodes the parameter descriptions from the firmware ELF's
flash: the decoding must be what the same firmware sends over the wire (PARAM_DESC,
through the simulated cart) for every parameter, and a scenario is checked against it."""

import link
import pytest
from gyrocart.errors import InputFileError
from gyrocart.hil import scenario as S
from gyrocart.hil.fwparams import load_table
from gyrocart.hil.runner import Runner
from gyrocart.protocol.messages import ParamClass, ParamType
from repo_paths import make


def test_elf_decoding_is_what_the_firmware_sends(fw_elf, syms):
    table = load_table(fw_elf)
    with link.Cart(fw_elf, syms) as c:
        c.boot()
        wire = link.table(c)
    assert len(wire) == len(table) > 0
    for d, p in zip(wire.params, table.values()):
        got = (p.id, p.name, p.type, p.unit, p.min, p.max, p.default, p.q, p.cls)
        sent = (d.id, d.name, ParamType(d.type), d.unit, d.min, d.max, d.default, d.q,
                ParamClass(d.cls))
        assert got == sent
    assert list(table) == [d.name for d in wire.params]      # id order
    assert table["tilt_sign"].cls == ParamClass.IDLE and table["k_alpha"].cls == ParamClass.LIVE


GOOD = 'name = "t"\nduration = 1.0\n[initial]\nphi_deg = 2.0\nalpha_deg = 25.0\n'


@pytest.mark.parametrize("params, words", [
    ("k_alfa = 3", "firmware.params.k_alfa: no such firmware parameter"),
    ("duty_max = 800", "firmware.params.duty_max: raw value 800 outside [0, 799]"),
])
def test_scenario_parameters_are_checked_against_the_elf(tmp_path, fw_elf, params, words):
    p = tmp_path / "s.toml"
    p.write_text(GOOD + "[firmware]\nparams = { %s }\n" % params)
    with pytest.raises(InputFileError) as e:
        S.load_scenario(str(p), None, elf=str(fw_elf))
    assert words in str(e.value) and "\n" not in str(e.value)


def test_runner_checks_the_scenario_against_its_own_elf(tmp_path, fw_elf):
    """A scenario changed after loading (or loaded for another firmware): the runner
    refuses it with the same one-line error before the harness starts."""
    p = tmp_path / "s.toml"
    p.write_text(GOOD)
    scn = S.load_scenario(str(p), None, elf=str(fw_elf))
    for params, words in (({"k_magic": 1}, "firmware.params.k_magic: no such firmware parameter"),
                          ({"tilt_sign": 2}, "firmware.params.tilt_sign: raw value 2 outside [-1, 1]")):
        bad = scn.with_(firmware=dict(scn.firmware, params=params))
        with pytest.raises(InputFileError) as e:
            Runner(bad, fw_elf, binary="/nonexistent/harness").run()
        assert words in str(e.value) and str(fw_elf) in str(e.value)
    bad = scn.with_(serial=[{"t": 0.1, "send": "get", "params": {"k_magic": 0}}])
    with pytest.raises(InputFileError, match="serial.0..params.k_magic: no such firmware parameter"):
        Runner(bad, fw_elf, binary="/nonexistent/harness").run()


def test_an_elf_without_the_table_is_a_clear_error(tmp_path):
    src = tmp_path / "m.c"
    src.write_text("int main(void) { return 0; }\n")
    elf = tmp_path / "m.elf"
    make("avr-probe", ELF=elf, SRCS=src)
    with pytest.raises(InputFileError, match="no param_entries in the ELF"):
        load_table(elf)
    with pytest.raises(InputFileError, match="make firmware"):
        load_table(tmp_path / "missing.elf")
