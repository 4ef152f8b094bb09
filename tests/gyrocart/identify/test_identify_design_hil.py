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
and motor value, friction included (randcart.py, seeds 1-3).  The flywheel's operating
speed (wheel.Omega_rpm, the person's choice, in the prior as in the truth) stays 5000 rpm
where the drawn wheel motor reaches it at full duty with a margin, else 0.85 of the speed
it reaches (randcart.operating_speed): random 3's motor (K_e +47 %) tops out at 3637 rpm,
and no design balances a cart whose firmware never gets to READY.  randcart draws the BODY's values too (m_B, I_B11.., d1), and identify has no body
experiment yet: the identified file keeps the prior's (the shipped) body, every body value
marked ASSUMED, so for the random carts the design is made on a model whose body is off -
the roll inertia J and the gravity term k7 of the identified file against the truth's:
random 1 -23 %, +3 %; random 2 +13 %, +18 %; random 3 +134 %, +140 % (as on a real cart
whose body was never measured).  Not hidden, and not mixed up with what identify measured:
- test_design_from_the_identified_file_...: the file as identify writes it.  Random 3's
  design cycles on the true cart: an expected failure (BODY_XFAIL, strict) until the body
  experiment is there;
- test_design_with_the_true_body_...: the identified file with the truth's body values
  put in (what a body experiment has to deliver): every cart must come to rest.
One identify session and both designs per cart (module fixture), about 1.5 min each.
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
    """One identify and two designs per cart, shared by the tests of that cart."""
    seed = request.param
    text = randcart.shipped_text() if seed is None else randcart.operating_speed(randcart.draw(seed)[0])[0]
    d = tmp_path_factory.mktemp("design%s" % ("shipped" if seed is None else seed))
    s = identify_session.session(d, text, true_body=True)
    s["seed"], s["dir"] = seed, d
    assert s["identify_rc"] == 0, s["identify_out"] + s["identify_err"]
    body = body_differences(s["truth"], s["identified"])
    s["what"] = "cart %s (%d rpm; the identified file's body off the truth: J %+.0f %%, k7 %+.0f %%)" % (
        "shipped" if seed is None else "random %d" % seed, round(load_cart(s["truth"]).Omega * 30 / 3.14159265),
        100 * body["J"], 100 * body["k7"])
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


BODY_XFAIL = {
    3: "the body experiment is not there yet: random 3's identified file keeps the shipped body, "
       "J +134 %, k7 +140 % off its own, and the design made on it cycles on the true cart "
       "(about +-0.2 deg phi, +-2.7 deg alpha after 3 s); with its true body (the other test) it rests",
}


def test_design_from_the_identified_file_brings_the_true_cart_to_rest(session, request):
    """The file as identify writes it (the body at the prior's values).  Where that body is
    too far off for the design to hold, the failure is expected (BODY_XFAIL, strict: when
    the body experiment makes it pass, the mark must go)."""
    if session["seed"] in BODY_XFAIL:
        request.applymarker(pytest.mark.xfail(strict=True, reason=BODY_XFAIL[session["seed"]]))
    ok, line = rests_on_the_true_cart(session, "design", "identified.toml")
    assert ok, line


def test_design_with_the_true_body_brings_the_true_cart_to_rest(session):
    """The identified file with the truth's body values (what a body experiment has to
    deliver): everything the gimbal and flywheel experiments measured, as they measured it."""
    ok, line = rests_on_the_true_cart(session, "design_tb", "identified-true-body.toml")
    assert ok, line
