"""The plant interface: what the runner asks of the simulated cart (docs/sim.md, "Your own plant").

The runner drives the unmodified firmware against any object with this interface.
The default is gyrocart.model.plant.Plant; Runner(plant=factory) takes another.
The factory is called as

    factory(cart, phi=..., alpha=..., phidot=..., alphadot=..., Omega=..., substeps=...)

once at boot (the cart held: phi = alpha = 0, Omega the flywheel's initial speed)
and once at the release (the scenario's initial state, the flywheel's speed then).
`cart` is the scenario's model.params.Cart (geometry, motors, bridges, sensors).

All quantities are SI (rad, rad/s, s, A, N): the runner turns angles into encoder
edges (coupling.Encoders) and the firmware's pins into the step's inputs.
"""

from typing import Protocol, Tuple


class PlantModel(Protocol):
    """A plant the runner can step.  Angles in rad, rates in rad/s.

    State attributes, read after every step: phi (the cart's tilt from upright),
    tilt (what the tilt sensor sees: the encoder on the tilt axis reads this one),
    alpha (gimbal angle), phidot, alphadot, Omega (flywheel speed), theta (flywheel
    angle, for the tachometer; it may wrap or grow without bound).
    While the cart is held (before the release) and once it lies on the ground, the
    runner writes phi, tilt, alpha, phidot, alphadot after a step; a plant must take
    those as its state for the next step.
    """

    phi: float
    tilt: float
    alpha: float
    phidot: float
    alphadot: float
    Omega: float
    theta: float

    def step(self, dt: float, gimbal_duty: float, gimbal_brake: bool, wheel_duty: float,
             wheel_brake: bool, F_d: float = 0.0) -> None:
        """Advance by dt seconds (one control tick, shorter at boot and after a reset) with
        the bridge inputs held: duties in [-1, 1] (signed: the DIR pin), brake = the
        bridge's BRAKE pin; a duty of 0 with brake False coasts (outputs off).  F_d: the
        disturbance force (N) of the scenario's pushes, positive toward positive phi."""

    def interpolate(self, s: float) -> Tuple[float, float, float, float]:
        """(phi, alpha, theta, tilt) at fraction s in [0, 1] of the last step (the runner
        asks at s = j / n_sub for the encoder edges inside a step; s = 1 is the state)."""

    @property
    def i_gimbal(self) -> float:
        """The gimbal motor's winding current over the last step, A (the bridge's current
        sense pin, the thermal model of the bridge)."""

    @property
    def i_wheel(self) -> float:
        """One wheel motor's winding current over the last step, A."""
