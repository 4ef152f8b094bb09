"""Errors of the serial link and of the cart, each with its own exit status.

All derive from gyrocart.errors.GyrocartError, so the command line prints them
as one line (`gyrocart: <message>`) and exits with `exit_status`; scripts can
tell the cases apart by that number (gyrocart.exits, shown in docs/usage.md).
"""

from .. import exits
from ..errors import GyrocartError


class DeviceError(GyrocartError):
    """Base of everything that goes wrong talking to the cart."""

    exit_status = exits.DEVICE


class NoSuchPort(DeviceError):
    """The port does not exist, or is not a serial port."""

    exit_status = exits.NO_SUCH_PORT


class PortBusy(DeviceError):
    """Another program holds the port (exclusive lock, or the driver says busy)."""

    exit_status = exits.PORT_BUSY


class PortPermissionDenied(DeviceError):
    """The operating system refuses to open the port for this user."""

    exit_status = exits.PORT_PERMISSION


class HandshakeFailed(DeviceError):
    """The port opened but no gyrocart answered HELLO: wrong device, wrong baud,
    or a firmware speaking another protocol version."""

    exit_status = exits.HANDSHAKE


class DeviceTimeout(DeviceError):
    """The cart stopped answering: no reply after the bounded retries."""

    exit_status = exits.TIMEOUT


class DeviceReset(DeviceError):
    """The cart restarted while a command was running (uptime went back,
    a reset counter went up, or it sent its BOOT frame)."""

    exit_status = exits.RESET


class DeviceRefused(DeviceError):
    """The firmware answered with an error status (busy, refused, range...)."""

    exit_status = exits.REFUSED


class VerifyFailed(DeviceError):
    """The firmware's acknowledgement or read-back differs from what was asked."""

    exit_status = exits.VERIFY


class ParameterError(DeviceError, ValueError):
    """An unknown parameter name or a value outside its range, caught on the
    host before anything was sent (a ValueError too: what the protocol layer's
    PARAM_SET builders raise for a value out of range)."""

    exit_status = exits.PARAMETER


class FirmwareMismatch(DeviceError):
    """A backup or log does not fit the firmware connected (names gone,
    values outside the new ranges): refused, nothing applied."""

    exit_status = exits.FIRMWARE_MISMATCH


class PortLost(DeviceError):
    """The open port failed under us: USB adapter unplugged, pty closed."""

    exit_status = exits.PORT_LOST
