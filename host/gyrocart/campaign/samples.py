"""A sample as files: the scenario and the cart file `gyrocart sim` runs.

Every run, in a worker, writes its sample's two files and loads them as `gyrocart sim`
does (hil.scenario.load_scenario); a failed run's files are written once more into the
campaign's output, where `gyrocart sim OUT/replay/run-N/scenario.toml` replays it alone,
the same run bit for bit (same cart, raw gains, criteria and noise seed).

In the generated scenario the gains and the compensation are the firmware's raw values
(converted once, with the nominal cart: spec.py), so the replay does not convert them
again with the sample's cart.
"""

import copy
import os
import tempfile

from ..errors import InputFileError
from . import tomlwrite

CART_FILE = "cart.toml"
SCENARIO_FILE = "scenario.toml"


def sample_docs(camp, values, seed, index=None):
    """(scenario document, cart document) of the sample with these values and seed."""
    cart = copy.deepcopy(camp.cart_doc)
    scn = copy.deepcopy(camp.scenario_doc)
    push = dict(camp.push)
    for p in camp.params:
        v = float(values[p.name])
        kind = p.target[0]
        if kind == "cart":
            _, sec, k, scale = p.target
            cart[sec][k] = v * scale
        elif kind == "initial":
            scn.setdefault("initial", {})[p.target[1]] = v
        else:
            push[p.target[1]] = v
    scn.pop("gains", None)
    scn.pop("schedule", None)
    scn.pop("compensation", None)
    scn["cart"] = CART_FILE
    scn["seed"] = int(seed)
    scn["name"] = "%s-%s" % (camp.name, "nominal" if index is None else "run-%d" % index)
    scn["description"] = "%s of campaign %s (%s)" % ("nominal sample" if index is None else "run %d" % index,
                                                     camp.name, os.path.basename(camp.path))
    fw = scn.setdefault("firmware", {})
    fw["params"] = dict(camp.fw_params)
    if push:
        scn["disturbance"] = list(scn.get("disturbance", [])) + [push]
    if camp.criteria:
        scn["criteria"] = dict(scn.get("criteria", {}), **camp.criteria)
    return scn, cart


def write_sample(directory, scn_doc, cart_doc, values=None):
    """The two files in `directory`; returns the scenario file's path."""
    os.makedirs(directory, exist_ok=True)
    note = "" if values is None else "\n".join("  %s = %r" % kv for kv in values.items())
    with open(os.path.join(directory, CART_FILE), "w") as f:
        f.write(tomlwrite.dumps(cart_doc, "A sampled cart of a robustness campaign (gyrocart campaign)."))
    spath = os.path.join(directory, SCENARIO_FILE)
    with open(spath, "w") as f:
        f.write(tomlwrite.dumps(scn_doc, "One run of a robustness campaign (gyrocart campaign); its values:\n"
                                + note))
    return spath


def load_sample(directory, scn_doc, cart_doc, root, table):
    """The sample's Scenario, loaded as `gyrocart sim` loads it; its cart is made once
    here, so that a sample which makes no cart is an InputFileError now."""
    from ..hil.scenario import load_scenario
    scn = load_scenario(write_sample(directory, scn_doc, cart_doc), root, table)
    scn.make_cart()
    return scn


def check_docs(camp, scn_doc, cart_doc, table, what):
    """The sample makes a valid cart and scenario (else a one-line InputFileError about `what`)."""
    from ..hil.harness import repo_root
    with tempfile.TemporaryDirectory(prefix="gyrocart-campaign-") as d:
        try:
            load_sample(d, scn_doc, cart_doc, repo_root(), table)
        except InputFileError as exc:
            raise InputFileError("%s: %s" % (what, str(exc).replace(d + os.sep, ""))) from None
