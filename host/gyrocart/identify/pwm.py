"""The duty the bridge sees for a firmware duty command in PWM steps.

Timer1 runs fast PWM with TOP = 799 (device.units.PWM_TOP): the pin goes high at BOTTOM and
low at the compare match after OCR, so a command of n steps is high for n + 1 of the 800
counts of a period (ATmega128 data sheet, fast PWM mode); the driver disconnects the pin for
0 (firmware/drv/motors.c).  The HIL measures the pin and shows the same (a command of 200
drives 201/800 = 0.25125).  The difference from n/799 is 0.4 % at 200 steps and 3 % at 35:
enough to bias the friction, which the low-duty pulses measure.
"""

import numpy as np

from ..device.units import PWM_TOP


def duty_fraction(steps):
    """Signed fraction of the supply (array or number) for commands in PWM steps."""
    s = np.asarray(steps, dtype=float)
    return np.where(s == 0, 0.0, np.sign(s) * (np.abs(s) + 1.0) / (PWM_TOP + 1))
