"""Controller gains of the paper's law M_u = -K_alpha alpha - C_alpha alphadot + K_phi phi (+ K_phidot phidot)."""

from dataclasses import dataclass, asdict

from ..errors import UsageError

NAMES = ("K_alpha", "C_alpha", "K_phi", "K_phidot")
UNITS = {"K_alpha": "N m/rad", "C_alpha": "N m s/rad", "K_phi": "N m/rad", "K_phidot": "N m s/rad"}


@dataclass(frozen=True)
class Gains:
    K_alpha: float
    C_alpha: float
    K_phi: float
    K_phidot: float = 0.0

    def as_dict(self):
        return asdict(self)

    def label(self):
        s = "K_alpha=%.4g, C_alpha=%.4g, K_phi=%.4g" % (self.K_alpha, self.C_alpha, self.K_phi)
        if self.K_phidot:
            s += ", K_phidot=%.4g" % self.K_phidot
        return s


def as_gains(g):
    if isinstance(g, Gains):
        return g
    if isinstance(g, dict):
        unknown = set(g) - set(NAMES)
        if unknown:
            raise UsageError("unknown gain(s): %s" % ", ".join(sorted(unknown)))
        missing = [n for n in NAMES[:3] if n not in g]
        if missing:
            raise UsageError("missing gain(s): %s" % ", ".join(missing))
        return Gains(**{k: float(v) for k, v in g.items()})
    if isinstance(g, (tuple, list)):
        return Gains(*[float(v) for v in g])
    raise UsageError("gains must be a Gains, a dict or a tuple, got %r" % (g,))
