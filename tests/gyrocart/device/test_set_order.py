"""A set of more than 31 parameters goes in several PARAM_SETs; the firmware checks the
gain schedule as a whole at each, so Cart.set puts the schedule's parameters first
(client.schedule_first), keeping the order of the rest."""

from types import SimpleNamespace

from gyrocart.device.client import MAX_IDS, schedule_first


def a(name):
    return (SimpleNamespace(name=name), 0)


def test_schedule_parameters_go_first_in_order_the_rest_kept():
    names = ["duty_max", "k_alpha", "phi_limit", "sched1_rpm", "wheel_arm", "tilt_cpr", "sched_n",
             "wheel_sag", "sched3_k_phi"]
    got = [p.name for p, _ in schedule_first([a(n) for n in names])]
    assert got == ["k_alpha", "sched1_rpm", "wheel_arm", "sched_n", "wheel_sag", "sched3_k_phi",
                   "duty_max", "phi_limit", "tilt_cpr"]


def test_every_schedule_parameter_fits_the_first_frame():
    sched = ["wheel_arm", "k_alpha", "c_alpha", "k_phi", "k_phidot", "wheel_sag", "sched_n"] + [
        "sched%d_%s" % (i, g) for i in (1, 2, 3) for g in ("rpm", "k_alpha", "c_alpha", "k_phi", "k_phidot")]
    first = schedule_first([a("x%d" % i) for i in range(30)] + [a(n) for n in sched])[:MAX_IDS]
    assert {p.name for p, _ in first} >= set(sched)
