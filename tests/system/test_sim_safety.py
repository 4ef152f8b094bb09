"""What a user types must not drop the simulated cart: end to end against
`gyrocart sim --pty` (the real firmware image in simavr on the plant model).

- `set` while BALANCING: a parameter of class idle (signs, geometry, speeds,
  limits; the firmware's own table says which) is refused whole, with the
  reason, and the cart keeps balancing; gains and trims still change.
- `params` shows each parameter's class, as the firmware describes it.
- `arm` on a cart lying beyond phi_limit is refused before the flywheel spins
  up, and the refusal says that the wheel is still turning.

The tests run in file order on one sim process, like a session.
"""

import time

import pytest

from sim_pty import js, ok, one_line, port_args, running_sim

SPEED = 4.0


@pytest.fixture(scope="module")
def sim_port(tmp_path_factory):
    with running_sim(tmp_path_factory.mktemp("sim"), SPEED) as port:
        yield port


@pytest.fixture
def g(gyrocart, sim_port):
    return lambda *argv: gyrocart(*port_args(sim_port), *argv)


def state(g):
    return js(g, "status", "--once")


def test_params_shows_each_class(g):
    rows = {r["name"]: r for r in js(g, "params")}
    assert rows["tilt_sign"]["class"] == "idle" and rows["wheel_arm"]["class"] == "idle"
    assert rows["k_alpha"]["class"] == "live" and rows["tilt_trim"]["class"] == "live"
    text = ok(g, "params").splitlines()
    head = text[0].split()
    assert "class" in head
    col = head.index("class")
    line = next(x for x in text if x.split()[:1] == ["tilt_sign"])
    assert line.split()[col] == "idle"


def test_set_while_balancing_refuses_what_would_drop_the_cart(g):
    assert js(g, "arm")["state_name"] == "BALANCING"
    time.sleep(1.0 / SPEED)
    for assign, name in (("tilt_sign=-1", "tilt_sign"), ("wheel_arm=9000", "wheel_arm")):
        status, _, err = g("set", "k_phidot=0.01", assign)
        line = one_line(err)
        assert status == 16, err
        assert name in line and "BALANCING" in line and "disarm first" in line and "nothing was changed" in line
    assert js(g, "get", "tilt_sign", "wheel_arm", "k_phidot") == {"tilt_sign": 1, "wheel_arm": 4000,
                                                                  "k_phidot": 0}
    ok(g, "set", "tilt_sign=1")                     # the value in force: no change, accepted
    ok(g, "set", "k_phidot=0.015625", "tilt_trim=2")   # gains and trims stay live
    assert js(g, "get", "k_phidot", "tilt_trim") == {"k_phidot": 0.015625, "tilt_trim": 2}
    ok(g, "set", "k_phidot=0", "tilt_trim=0")
    time.sleep(2.0 / SPEED)
    s = state(g)
    assert s["state_name"] == "BALANCING" and abs(s["phi_deg"]) < 5, s


def test_arm_on_a_fallen_cart_is_refused_before_the_spin_up(g):
    ok(g, "disarm")                                   # READY: gimbal braked, the cart falls
    deadline = time.monotonic() + 20
    while abs(state(g)["phi_deg"]) < 20:
        assert time.monotonic() < deadline, "the disarmed cart did not fall"
        time.sleep(0.2)
    ok(g, "disarm")                                   # INIT: the flywheel coasts down
    s0 = state(g)
    assert s0["state_name"] == "INIT" and s0["wheel_rpm"] > 1000, s0
    status, _, err = g("arm")
    line = one_line(err)
    assert status == 16 and "TILT" in line and "state INIT" in line, err
    assert "flywheel is still turning" in line and "coasting down" in line, err
    time.sleep(1.0 / SPEED)
    s1 = state(g)
    # not spun up: still INIT, the wheel slower than before
    assert s1["state_name"] == "INIT" and s1["wheel_rpm"] < s0["wheel_rpm"], (s0, s1)
