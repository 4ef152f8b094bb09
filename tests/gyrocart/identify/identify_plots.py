"""Regenerate docs/figures/identify/{gimbal,flywheel}.png (`make identify-plots`): the plots
`gyrocart identify --plot DIR` writes, from a simulated run of the shipped cart.

The shipped cart file runs in `gyrocart sim bringup --pty --hand`; `gyrocart identify`
(both experiments, the hand doing what the prompts ask: tests/gyrocart/identify/
identify_session.py) from the shipped file as the prior writes the plots into a
temporary directory; they are copied to the output directory (default docs/figures/
identify) when each is under 150 KB.  Needs the built firmware and HIL (`make sim` builds
them).  About a minute.  (Here, not in tools/: it drives the simulated cart with the
tests' own helpers, and only the tests may import those.)
"""

import os
import shutil
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", ".."))
sys.path[:0] = [os.path.join(ROOT, "tests", "support"), os.path.join(ROOT, "tests", "gyrocart", "identify")]

import identify_session  # noqa: E402
import randcart  # noqa: E402

MAX_BYTES = 150 * 1024
NAMES = ("gimbal.png", "flywheel.png")


def main(argv):
    out = argv[1] if len(argv) > 1 else os.path.join(ROOT, "docs", "figures", "identify")
    with tempfile.TemporaryDirectory() as d:
        plots = os.path.join(d, "plots")
        os.mkdir(plots)
        s = identify_session.session(d, randcart.shipped_text(), plot_dir=plots, design=False)
        if s["identify_rc"] != 0:
            sys.stderr.write("identify-plots: identify failed (status %d):\n%s%s" % (
                s["identify_rc"], s["identify_out"], s["identify_err"]))
            return 1
        for n in NAMES:
            size = os.path.getsize(os.path.join(plots, n))
            if size > MAX_BYTES:
                sys.stderr.write("identify-plots: %s is %d KB, more than %d KB\n" % (n, size // 1024,
                                                                                 MAX_BYTES // 1024))
                return 1
        os.makedirs(out, exist_ok=True)
        for n in NAMES:
            shutil.copyfile(os.path.join(plots, n), os.path.join(out, n))
            print("wrote %s (%d KB)" % (os.path.join(out, n), os.path.getsize(os.path.join(out, n)) // 1024))
        print(s["identify_out"].split("identified (1 sigma):")[-1].strip())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
