"""identify's gimbal experiment takes a pulse only if the gimbal was at rest before it
(identify.run.at_rest_before): still, or chattering by one count between two (an encoder
stopped on an edge, which position noise in the HIL and vibration on a real cart show);
moving by more, or no record before the pulse, is not at rest."""

import numpy as np

from gyrocart.identify.run import at_rest_before


def test_still_and_one_count_of_chatter_are_rest():
    assert at_rest_before(np.array([5, 5, 5, 5, 9, 20]), 4)
    assert at_rest_before(np.array([5, 6, 5, 6, 6, 5, 12]), 6)
    assert at_rest_before(np.array([-3, -2, -2, -3, 0]), 4)


def test_two_counts_or_no_record_before_the_pulse_is_not():
    assert not at_rest_before(np.array([5, 6, 7, 7, 12]), 4)
    assert not at_rest_before(np.array([5, 4, 6, 5, 12]), 4)
    assert not at_rest_before(np.array([5, 12, 20]), 0)
