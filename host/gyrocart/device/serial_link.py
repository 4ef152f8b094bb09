"""The serial port under the client: open it exclusively, move bytes, and turn
the operating system's refusals into the tool's one-line errors.

This layer knows nothing about frames; gyrocart.device.client builds on it.
"""

import errno
import select
import termios

import serial

from .errors import DeviceError, NoSuchPort, PortBusy, PortLost, PortPermissionDenied

# The firmware's link (docs/protocol.md): USART0, 250000 baud, 8N1.
DEFAULT_BAUD = 250000

_NO_PORT = {errno.ENOENT, errno.ENXIO, errno.ENODEV, errno.ENOTDIR, errno.EISDIR}
_DENIED = {errno.EACCES, errno.EPERM, errno.EROFS}
_BUSY = {errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK}


def classify_open_error(port, exc):
    """Map a failure of serial.Serial(port) to a DeviceError (returned, not raised).

    pyserial reports the errno of the failing os.open in exc.errno; an
    exclusive-lock failure (flock) also carries EAGAIN; a path that is not a
    terminal fails later, in the termios calls, with ENOTTY inside the message.
    """
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code is None and isinstance(exc, OSError) and exc.args and isinstance(exc.args[0], int):
        code = exc.args[0]
    if code in _NO_PORT:
        return NoSuchPort("no such port: %s" % port)
    if code in _DENIED:
        return PortPermissionDenied(
            "permission denied opening %s (on Linux: add yourself to the group "
            "owning it, e.g. `dialout`, and log in again)" % port)
    if code in _BUSY or "exclusively lock" in text:
        return PortBusy("port busy: %s is open in another program" % port)
    if "Inappropriate ioctl" in text or code == errno.ENOTTY:
        return NoSuchPort("%s is not a serial port" % port)
    return DeviceError("cannot open %s: %s" % (port, text))


class SerialLink:
    """An open serial port: bytes in and out, nothing more.

    SerialLink(port, baud) opens the port exclusively (pyserial's flock, so a
    second gyrocart, or any program that also locks, gets PortBusy) in raw
    8N1 mode.  Reads never block longer than asked.
    """

    def __init__(self, port, baud=DEFAULT_BAUD):
        if not port:
            raise NoSuchPort("no port given: use --port PORT or set GYROCART_PORT")
        self.port = port
        self.baud = baud
        try:
            self._ser = serial.Serial(port, baud, timeout=0, write_timeout=2.0, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise classify_open_error(port, exc) from None

    def write(self, data):
        """Send bytes; a port that vanished (USB unplugged) is a DeviceError."""
        try:
            self._ser.write(data)
            self._ser.flush()
        except (serial.SerialException, OSError) as exc:
            raise PortLost("lost %s while writing (unplugged?): %s" % (self.port, exc)) from None

    def read(self, wait):
        """Bytes available now, waiting at most `wait` seconds for the first one."""
        try:
            if not self._ser.in_waiting:
                # pyserial's timeout=0 read never blocks: wait on the descriptor.
                select.select([self._ser.fileno()], [], [], max(wait, 0.0))
            return self._ser.read(self._ser.in_waiting)
        except (serial.SerialException, OSError) as exc:
            raise PortLost("lost %s while reading (unplugged?): %s" % (self.port, exc)) from None

    def discard_input(self):
        """Drop whatever is waiting in the receive buffer (stale replies, telemetry)."""
        try:
            self._ser.reset_input_buffer()
        except (serial.SerialException, OSError, termios.error):
            pass

    def close(self):
        self._ser.close()
