"""Opening the port and the handshake going wrong, over real ptys with pyserial:
each case is a one-line message and its own exit status, never a traceback.

Exit statuses (docs/usage.md): 10 no such port, 11 busy, 12 permission denied,
13 handshake failed (wrong device / wrong baud), 2 usage."""

import os
import random
import threading
import time

import serial


def is_root():
    return hasattr(os, "geteuid") and os.geteuid() == 0


def one_line(err):
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1 and lines[0].startswith("gyrocart: "), err
    assert "Traceback" not in err
    return lines[0]


def test_no_such_port(gyrocart, tmp_path):
    status, out, err = gyrocart("--port", tmp_path / "ttyNOPE", "info")
    assert status == 10
    assert "no such port" in one_line(err)


def test_not_a_serial_port(gyrocart, tmp_path):
    f = tmp_path / "plain-file"
    f.write_text("not a tty")
    status, _, err = gyrocart("--port", f, "info")
    assert status == 10
    assert "not a serial port" in one_line(err)


def test_no_port_given(gyrocart):
    status, _, err = gyrocart("info")
    assert status == 2
    assert "GYROCART_PORT" in one_line(err)


def test_port_from_environment(gyrocart, monkeypatch, tmp_path):
    monkeypatch.setenv("GYROCART_PORT", str(tmp_path / "ttyENV"))
    status, _, err = gyrocart("info")
    assert status == 10 and "ttyENV" in one_line(err)


def test_port_busy(gyrocart, pty_pair):
    _, path = pty_pair
    holder = serial.Serial(path, 250000, exclusive=True)   # another program has it
    try:
        status, _, err = gyrocart("--port", path, "info")
    finally:
        holder.close()
    assert status == 11
    assert "busy" in one_line(err)


def test_permission_denied(gyrocart, pty_pair):
    """A pty the OS refuses to open for this user.  As root (where chmod does
    not stop anyone) the command runs in a child that has dropped to `nobody`;
    otherwise the node is made unreadable."""
    _, path = pty_pair
    if not is_root():
        os.chmod(path, 0)
        status, _, err = gyrocart("--port", path, "info")
        assert status == 12 and "permission denied" in one_line(err)
        return
    os.chmod(path, 0o600)
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                       # child: an ordinary user running the tool
        try:
            os.close(r)
            os.setgid(65534)
            os.setuid(65534)
            status, _, err = gyrocart("--port", path, "info")
            os.write(w, ("%d\n%s" % (status, err)).encode())
        finally:
            os._exit(0)
    os.close(w)
    data = b""
    while True:
        chunk = os.read(r, 4096)
        if not chunk:
            break
        data += chunk
    os.close(r)
    os.waitpid(pid, 0)
    status, err = data.decode().split("\n", 1)
    assert int(status) == 12, err
    assert "permission denied" in one_line(err)


def test_silent_device_fails_handshake(gyrocart, pty_pair):
    """Nothing answers (wrong device, unpowered, or a port that is not the cart)."""
    _, path = pty_pair
    t0 = time.monotonic()
    status, _, err = gyrocart("--port", path, "info", "--timeout", "0.05", "--retries", "2")
    elapsed = time.monotonic() - t0
    assert status == 13
    assert "no answer to HELLO" in one_line(err)
    assert elapsed < 2.0               # bounded: 3 attempts of 50 ms, not a hang


def test_garbage_fails_handshake(gyrocart, pty_pair):
    """What a wrong baud rate looks like: bytes arrive but never a valid frame."""
    master, path = pty_pair
    stop = threading.Event()
    rng = random.Random(6)

    def noise():
        while not stop.is_set():
            try:
                os.write(master, bytes(rng.randrange(256) for _ in range(64)))
            except BlockingIOError:
                pass
            time.sleep(0.003)
    t = threading.Thread(target=noise, daemon=True)
    t.start()
    try:
        status, _, err = gyrocart("--port", path, "--baud", "115200", "info")
    finally:
        stop.set()
        t.join()
    assert status == 13
    line = one_line(err)
    assert "bytes received but no valid gyrocart frame" in line and "115200" in line


def test_a_trickle_on_the_line_does_not_stall_the_handshake(gyrocart, device):
    """Another program writes to the cart's line: a false start (sync, LEN 96) kept alive
    by one byte every 30 ms, so the cart's receiver never reaches its 50 ms idle timeout
    and takes every HELLO for the rest of that frame.  The tool resynchronizes (it fills
    the partial frame before it retries) and the handshake succeeds."""
    d = device()
    other = os.open(d.port, os.O_WRONLY | os.O_NOCTTY)
    stop = threading.Event()

    def trickle():
        while not stop.is_set():
            os.write(other, b"\x00")
            time.sleep(0.03)
    try:
        os.write(other, b"\xa5\x5a\x60\x01\x07")
        # the trickle follows at once: a 50 ms pause would let the idle timeout drop it
        t = threading.Thread(target=trickle, daemon=True)
        t.start()
        time.sleep(0.1)
        status, out, err = gyrocart("--port", d.port, "info")
    finally:
        stop.set()
        os.close(other)
    assert status == 0, err
    assert "hostdev-1" in out


def test_silent_line_message_names_a_busy_line(gyrocart, pty_pair):
    _, path = pty_pair
    status, _, err = gyrocart("--port", path, "info", "--timeout", "0.05", "--retries", "1")
    assert status == 13 and "busy line" in one_line(err)
