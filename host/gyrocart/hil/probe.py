"""What a firmware image can do in the HIL, found by running it briefly.

The scenario tests need a firmware that speaks the serial protocol (and balances);
the lockstep tests need only one that runs.  probe() answers which, so a test
can say precisely why it does not apply to the image at hand.
"""

from . import board
from . import frames
from . import harness as H

F_CPU = board.clock().f_cpu


def speaks_protocol(elf, binary=None):
    """True if the firmware answers HELLO with an identity frame (0x81) within 50 ms."""
    with H.Harness(elf, pin=False, binary=binary) as h:
        h.step(F_CPU // 100)                      # 10 ms of boot
        h.step(F_CPU // 1000, uart=[(0, b) for b in frames.encode(frames.HELLO, 1)])
        rx = frames.Receiver()
        for _ in range(50):
            out = h.step(F_CPU // 1000)
            for fr in rx.feed(bytes(b for _, b in out.uart)):
                if fr.type == frames.HELLO | 0x80:
                    return True
    return False
