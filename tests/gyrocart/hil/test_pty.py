"""`gyrocart sim --pty`: USART0 on a pseudo-terminal that pyserial opens like a port,
paced to the wall clock, ended cleanly by SIGTERM or Ctrl-C (SIGINT) with nothing left behind."""

import os
import re
import signal
import subprocess
import sys
import time

import pytest
import serial

from gyrocart.hil import frames

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)


def children(pid):
    out = set()
    for task in os.listdir("/proc/%d/task" % pid):
        with open("/proc/%d/task/%s/children" % (pid, task)) as f:
            out |= {int(x) for x in f.read().split()}
    return out


def start(args, hil_elf, hil_binary, tmp_path):
    env = dict(os.environ, GYROCART_HIL=hil_binary)
    p = subprocess.Popen([sys.executable, "-m", "gyrocart", "sim", "--pty", "--elf", hil_elf,
                          "--eeprom", str(tmp_path / "ee.bin")] + args,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         cwd=str(tmp_path))
    line = p.stdout.readline()
    m = re.search(r"(/dev/pts/\d+)", line)
    assert m, line + p.stderr.read()
    return p, m.group(1)


@pytest.mark.parametrize("sig,mode", [(signal.SIGTERM, "pipes"), (signal.SIGINT, "pipes"),
                                      (signal.SIGTERM, "default"), (signal.SIGINT, "default")])
def test_pty_talks_to_the_firmware_and_ends_cleanly(sig, mode, hil_elf, hil_binary, tmp_path):
    """--pipes: the harness is a child process, which must be gone at the end; by default
    the harness runs in the sim's own process where it is built (gyrocart.hil.inproc):
    no child at all then, or (not built) the same child as with --pipes."""
    from gyrocart.hil import inproc
    p, path = start(["--speed", "2"] + (["--pipes"] if mode == "pipes" else []), hil_elf, hil_binary,
                    tmp_path)
    try:
        time.sleep(0.3)
        hello = frames.encode(frames.HELLO, 7)
        # The firmware's BOOT frame comes first if it booted after the port was opened
        # (a slow start, under load: opening the port discards what came before).
        with serial.Serial(path, 250000, timeout=0.1) as port:
            port.write(hello)
            got = b""
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and not [f for f in frames.Receiver().feed(got)
                                                       if f.type != frames.BOOT]:
                got += port.read(256)
        found = [f for f in frames.Receiver().feed(got) if f.type != frames.BOOT]
        # the firmware answers HELLO (0x81); a firmware without the protocol echoes it
        assert found and found[0].type in (frames.HELLO | 0x80, frames.HELLO), got
        # the firmware answered: the harness runs by now (the sim starts it after
        # printing the path, which can take longer than any fixed wait under load)
        kids = children(p.pid)
        if mode == "pipes" or not inproc.available(hil_binary):
            assert kids, "no harness process under the sim"
        else:
            assert not kids, "the harness should run in the sim's process"
        p.send_signal(sig)
        out, err = p.communicate(timeout=15)
        assert p.returncode == 0, err
        for k in kids:
            assert not os.path.exists("/proc/%d" % k) or open("/proc/%d/stat" % k).read().split()[2] == "Z"
        assert (tmp_path / "ee.bin").stat().st_size == 4096     # the EEPROM was saved at the end
        m = re.search(r"([\d.]+) s simulated in ([\d.]+) s", out)
        assert m, out
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_pty_run_is_paced_and_ends_at_duration(hil_elf, hil_binary, tmp_path):
    p, path = start(["--speed", "2", "--duration", "1.0"], hil_elf, hil_binary, tmp_path)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err
    sim, wall = map(float, re.search(r"([\d.]+) s simulated in ([\d.]+) s", out).groups())
    # --duration counts from the end of boot (the cart is held until armed)
    assert 1.0 <= sim <= 1.1
    # paced: never faster than twice real time (the lockstep alone runs several times
    # faster); the upper bound only catches a run that did not pace at all sensibly,
    # loose because other load on the machine can slow any run down
    assert 0.95 * sim / 2 <= wall <= 3 * sim / 2 + 1.0


def test_pty_sends_nothing_on_the_users_behalf(protocol_elf, hil_binary, tmp_path):
    """On a pseudo-terminal the person drives the firmware: after a second of simulated
    time nobody has armed it (STATUS: state INIT) and no telemetry was started."""
    p, path = start(["--speed", "4"], protocol_elf, hil_binary, tmp_path)
    try:
        time.sleep(0.5)
        with serial.Serial(path, 250000, timeout=0.1) as port:
            port.write(frames.encode(frames.STATUS, 9))
            rx, found = frames.Receiver(), []
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and not any(f.type == frames.STATUS | 0x80 for f in found):
                found += rx.feed(port.read(256))
        st = [f for f in found if f.type == frames.STATUS | 0x80]
        assert st and st[0].payload[1] == frames.STATES.index("INIT"), found
        assert not any(f.type == frames.TELEMETRY for f in found)
    finally:
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=15)
