"""Power loss during a save (CI size): power cut during a PARAM_SAVE over the older of two records, at
cut points every 2 ticks from the request to past the reply, each also with the byte in
flight torn; after each power-up the parameters are exactly the old set or exactly the
new one.  `make reliability` cuts every 1000 cycles (reliability/powerloss.py)."""

from reliability import powerloss

STRIDE = 32000


def test_power_cut_during_save_leaves_old_or_new(hil_ready):
    r = powerloss.run(hil_ready, stride=STRIDE)
    assert not r.failures, r.failures[:5]
    cut = r.outcomes["as cut"]
    # the cuts really span the save: early ones find the old set, late ones the new
    assert cut["old"] > 0 and cut["new"] > 0 and cut["other"] == 0, cut
    assert r.save_cycles > 10 * 16000           # the save takes ticks (one byte per pass)
    torn = sum(v["old"] + v["new"] for k, v in r.outcomes.items() if k.startswith("torn"))
    assert torn >= 10, r.outcomes                # a torn byte was tried at many cuts
    assert len(r.cuts) == len(range(0, r.save_cycles + 4 * 16000 + 1, STRIDE))
