"""Talking to the cart over its serial link (docs/protocol.md, docs/usage.md).

    from gyrocart.device import Cart
    with Cart("/dev/ttyUSB0") as cart:
        cart.identity(); cart.status(); cart.params(); cart.get(["k_alpha"])
        cart.set({"k_alpha": -0.08}); cart.save(); cart.stream(100)

Layers: serial_link (the port), wire (frames and messages, from
gyrocart.protocol), client (requests, retries, reset detection), params
(descriptions and units), stream, backup, logfile.
"""

from .client import Cart
from .errors import (DeviceError, DeviceRefused, DeviceReset, DeviceTimeout, FirmwareMismatch,
                     HandshakeFailed, NoSuchPort, ParameterError, PortBusy, PortLost,
                     PortPermissionDenied, VerifyFailed)

__all__ = ["Cart", "DeviceError", "DeviceRefused", "DeviceReset", "DeviceTimeout",
           "FirmwareMismatch", "HandshakeFailed", "NoSuchPort", "ParameterError", "PortBusy",
           "PortLost", "PortPermissionDenied", "VerifyFailed"]
