"""Design from the identified cart file brings the simulated TRUE cart to rest.

What a person does (docs/identify.md, docs/usage.md step 5): `gyrocart identify` on the
cart (both experiments; identify_session.py plays the hand), then `gyrocart design
--cart identified.toml --push` on the same cart - the gains and the friction
compensation designed on the identified model, converted to firmware units through the
identified motor model, checked, pushed and read back.  Then the balance (hil/scenarios/
balance.toml: phi0 2 deg, alpha0 25 deg, the flywheel at speed) runs on the TRUE cart file
with exactly the firmware parameters design pushed (its "raw" values, not the scenario's
[gains]/[compensation], which would be converted with the truth's motor), and must meet
the friction criteria: balancing at the end, and from 3 s on |phi| < 0.1 deg and |alpha|
< 1 deg.

The carts: the shipped one and three drawn at random within +-50 % of every mechanical
and motor value, friction included (randcart.py, seeds 1-3), the body's values (m_B,
I_B11.., d1) too.  The flywheel's operating speed (wheel.Omega_rpm, the person's choice,
in the prior as in the truth) stays 5000 rpm where the drawn wheel motor reaches it at
full duty with a margin, else 0.85 of the speed it reaches (randcart.operating_speed):
random 3's motor (K_e +47 %) tops out at 3637 rpm, and no design balances a cart whose
firmware never gets to READY.

The procedure has two rounds, as docs/identify.md gives it: the gimbal and flywheel
experiments on the stand write identified.toml, whose body is still the prior's (the
shipped body: for random 3 its J and k7 are 2.3 times the truth's), and the design from it
is pushed; with that design the cart is armed and let go, the body experiment writes
identified-body.toml, and the design from that is the one checked here.  The first
round's design is checked too, for what it is: it must balance the true cart without
falling (the body experiment needs that), not necessarily rest.
One identify session (three experiments) and two designs per cart (module fixture).
"""

import json
import os
import subprocess
import sys

import pytest

import hilsim
import identify_session
import randcart
from gyrocart.model.cart import load_cart
from gyrocart.tomlfile import tomllib
from repo_paths import ROOT

CARTS = [None, 1, 2, 3]       # None: the shipped cart; else randcart.draw(seed)
BALANCE = os.path.join(ROOT, "hil", "scenarios", "balance.toml")


@pytest.fixture(autouse=True)
def built():
    missing = [p for p in (hilsim.ELF, hilsim.HIL) if not os.path.exists(p)]
    if missing:
        pytest.fail("%s missing: run the tests through `make test`" % ", ".join(missing))


def balance_on(path, truth, raw, bench=None):
    """balance.toml on the cart file `truth`, its firmware parameters with `bench` (those the
    identify bench gave the firmware) and `raw` (what design pushed) in place of [gains] and
    [compensation]."""
    doc = tomllib.loads(open(BALANCE).read())
    params = dict(doc["firmware"]["params"], **(bench or {}))
    params.update(raw)
    lines = ['name = "balance_identified"', 'duration = %r' % doc["duration"], 'seed = %d' % doc["seed"],
             'cart = "%s"' % truth, "", "[initial]"]
    lines += ["%s = %s" % (k, json.dumps(v)) for k, v in doc["initial"].items()]
    lines += ["", "[firmware]", "params = { %s }" % ", ".join("%s = %d" % kv for kv in sorted(params.items())),
              "", "[criteria]"]
    lines += ["%s = %s" % (k, json.dumps(v)) for k, v in doc["criteria"].items()]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def body_differences(truth, identified):
    """How the identified file's body (J about the rail, k7 g) differs from the truth's."""
    t, i = load_cart(truth).k, load_cart(identified).k
    return {k: (i[k] - t[k]) / t[k] for k in ("J", "k7")}


@pytest.fixture(scope="module", params=CARTS, ids=lambda s: "shipped" if s is None else "random%d" % s)
def session(request, tmp_path_factory):
    """One identify session and two designs per cart, shared by the tests of that cart."""
    seed = request.param
    text = randcart.shipped_text() if seed is None else randcart.operating_speed(randcart.draw(seed)[0])[0]
    d = tmp_path_factory.mktemp("design%s" % ("shipped" if seed is None else seed))
    s = identify_session.session(d, text, body=True)
    s["seed"], s["dir"] = seed, d
    assert s["identify_rc"] == 0, s["identify_out"] + s["identify_err"]
    body = body_differences(s["truth"], s["identified"])
    s["what"] = "cart %s (%d rpm; the identified file's body off the truth: J %+.0f %%, k7 %+.0f %%)" % (
        "shipped" if seed is None else "random %d" % seed, round(load_cart(s["truth"]).Omega * 30 / 3.14159265),
        100 * body["J"], 100 * body["k7"])
    if s.get("body_rc") == 0:
        b = body_differences(s["truth"], s["identified_body"])
        s["what"] += "; after the body experiment: J %+.2f %%, k7 %+.2f %%" % (100 * b["J"], 100 * b["k7"])
    return s


def rests_on_the_true_cart(s, key, name):
    """design's JSON s[key] pushed; the balance on the true cart with it: (passed, line)."""
    res_d = s[key]
    assert s[key + "_rc"] == 0 and res_d is not None and res_d["pushed"], "%s: design --cart %s refused " \
        "(status %s): %s %s" % (s["what"], name, s[key + "_rc"], s[key + "_err"], s[key + "_out"])
    raw = res_d["raw"]
    scn = balance_on(str(s["dir"] / ("balance-%s.toml" % key)), s["truth"], raw, s["bench_params"])
    p = subprocess.run([sys.executable, "-m", "gyrocart", "sim", scn, "--json"], capture_output=True,
                       text=True, timeout=600, cwd=str(s["dir"]))
    res = json.loads(p.stdout)
    assert any(c["name"] == "rest" for c in res["criteria"]), res["criteria"]
    failed = [c["detail"] for c in res["criteria"] if not c["passed"]]
    r = res.get("rest") or {}
    si = res_d["si_held"]
    line = ("%s, design from %s: K_alpha %.4g, C_alpha %.4g, K_phi %.4g, compensation %s; on the true "
            "cart %s, from 3 s on max |phi| %.3g deg, max |alpha| %.3g deg%s" % (
                s["what"], name, si["K_alpha"], si["C_alpha"], si["K_phi"],
                {k: v for k, v in res_d["compensation"].items() if v and k not in ("width", "dither_ticks",
                                                                                  "observer_max")},
                res["final_state"], r.get("max_abs_phi_deg", float("nan")),
                r.get("max_abs_alpha_deg", float("nan")), "" if not failed else ": FAILS " + "; ".join(failed)))
    print(line)
    return p.returncode == 0 and not failed, line


def test_the_first_rounds_design_balances_the_true_cart(session):
    """The design from the gimbal and flywheel experiments alone (the body the prior's) keeps
    the true cart up - the body experiment runs on it - and the cart armed and balancing."""
    res_d = session["design"]
    assert session["design_rc"] == 0 and res_d is not None and res_d["pushed"], session["design_err"]
    assert session.get("body_armed"), session["what"] + ": " + session.get("body_arm_why", "not armed")


def test_design_from_the_identified_file_brings_the_true_cart_to_rest(session):
    """The file as the whole procedure writes it (gimbal, flywheel, then body)."""
    assert session.get("body_rc") == 0, "%s: the body experiment: %s %s %s" % (
        session["what"], session.get("body_arm_why", ""), session.get("body_out", ""), session.get("body_err", ""))
    ok, line = rests_on_the_true_cart(session, "design_body", "identified-body.toml")
    assert ok, line

