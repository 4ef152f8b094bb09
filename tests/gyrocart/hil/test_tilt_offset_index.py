"""The HIL's set-up passes the tilt encoder's index whatever the sensor's zero error:
the index is where the encoder reads 0, at tilt -offset (cart file), so a cart whose
offset is larger than the set-up's lead (INDEX_LEAD states) is still referenced and
can be armed, with phi0 on either side."""

import math

import pytest

from gyrocart.hil import results
from gyrocart.hil.fwparams import load_table
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario
from gyrocart.model.cart import SCALED_CART
from repo_paths import FW_ELF, ROOT

SCENARIO = open(ROOT / "hil" / "scenarios" / "balance.toml").read() \
    .replace("duration = 10.0", "duration = 0.5").replace('seed = 1', 'seed = 1\ncart = "cart.toml"') \
    .replace("phi_deg = 2.0", "phi_deg = PHI0")


@pytest.mark.parametrize("offset_deg,phi0", [(-0.3, -2.0), (0.3, 2.0), (-0.3, 0.2)])
def test_a_cart_with_a_tilt_offset_is_referenced_and_armed(tmp_path, offset_deg, phi0):
    cart = open(SCALED_CART).read().replace("offset = 0.0                 # zero-trim error",
                                            "offset = %r # zero-trim error" % math.radians(offset_deg))
    assert "%r" % math.radians(offset_deg) in cart
    (tmp_path / "cart.toml").write_text(cart)
    (tmp_path / "s.toml").write_text(SCENARIO.replace("PHI0", repr(phi0)))
    table = load_table(FW_ELF)
    scn = load_scenario(str(tmp_path / "s.toml"), str(ROOT), table)
    run = Runner(scn, str(FW_ELF), pin=False).run()
    s = results.summarize(run, results.phi_limit_rad(scn, table, scn.make_cart()))
    refused = [e for _, e in run.events if e.startswith("reply 0xA0 status") and not e.endswith("status 0")]
    assert not refused and s["final_state"] == "BALANCING", run.events
