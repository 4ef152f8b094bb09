"""Write the seed inputs of the fuzz targets (tests/firmware/fuzz/corpus/*/seed-*): one valid
example of each request kind, so the fuzzer starts from the protocol's real shapes.
The rest of the corpus is what `make reliability` kept (libFuzzer -merge=1: inputs that
add coverage).  Run from the repository root:  python3 tests/firmware/fuzz/seeds.py"""

import os
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "..", "host"))
from gyrocart.protocol import messages  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def record(type_, payload=b"", flags=0):
    """One dispatcher-target record: {type, len, flags, payload} (fuzz_dispatch.c)."""
    return bytes([type_, len(payload), flags]) + payload


def main():
    le = lambda *v: struct.pack("<" + "BH" * (len(v) // 2), *v)  # noqa: E731
    dispatch = {
        "hello": record(0x01),
        "status": record(0x02),
        "desc": record(0x10, b"\x00") + record(0x10, b"\x1c") + record(0x10, b"\x40"),
        "get": record(0x11, bytes(range(29))),
        "set": record(0x12, le(0, 100, 2, 5000)) + record(0x11, b"\x00\x02"),
        "set_range": record(0x12, le(5, 0xFFFF, 5, 1)),
        "save_load": record(0x12, le(1, 7)) + record(0x13, flags=1) + record(0x14) + record(0x15),
        "arm": record(0x20) + record(0x20) + record(0x21) + record(0x22),
        "telem": record(0x30, b"\x64\x00", flags=4) + record(0x30, b"\xff\xff"),
        "unknown": record(0x3F) + record(0x40) + record(0xC1, b"\x00"),
    }
    deframe = {
        "one": b"\x00" + messages.hello(1),
        "two": b"\x00" + messages.status(2) + messages.param_get(3, [0, 1, 2]),
        "noise": b"\x07" + b"\xa5\x5a\xff" + messages.arm(4) + b"\xa5" + messages.hello(5),
        "truncated": b"\x00" + messages.param_set(6, [(0, 1)])[:-3] + messages.hello(7),
    }
    for target, seeds in (("dispatch", dispatch), ("deframe", deframe)):
        d = os.path.join(HERE, "corpus", target)
        os.makedirs(d, exist_ok=True)
        for name, data in seeds.items():
            with open(os.path.join(d, "seed-" + name), "wb") as f:
                f.write(data)


if __name__ == "__main__":
    main()
