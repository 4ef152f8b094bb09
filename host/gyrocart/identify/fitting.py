"""Least squares with uncertainties: the one fitting routine every experiment uses.

The parameters are fitted as p = log(value / prior): every value stays positive and
the steps are relative, whatever the value's size.  After scipy.optimize.least_squares
converges, the covariance of p is (J^T J)^-1 s^2, J the Jacobian at the optimum and
s^2 = sum(r^2) / (n - m) the residual variance (the noise level is estimated from the
fit itself, not assumed); the standard deviation of a value is then value * sigma(p),
to first order.  This treats the residuals as independent, which quantization and
sensor noise are; a model error that is not noise makes them correlated and the
sigma too small (the tests check that the sigmas cover the truth).
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares


@dataclass
class FitResult:
    names: tuple
    values: dict          # name -> fitted value
    sigma: dict           # name -> 1-sigma
    nuisance: np.ndarray  # fitted nuisance parameters (offsets), not reported
    rms: float            # residual RMS (the unit of the residuals)
    n: int                # residuals
    cost: float

    def rel(self, name):
        return self.sigma[name] / abs(self.values[name])


def fit(residuals, names, priors, n_nuisance=0, nuisance0=None, max_nfev=400, profiled=0):
    """Fit values (log-scaled around `priors`, a dict) plus n_nuisance linear-scale
    nuisance parameters.  residuals(values_dict, nuisance_array) -> 1-D array.
    `profiled`: how many further parameters the residual function eliminates itself
    (an offset per segment, set to its optimum by subtracting the mean): they count
    in the degrees of freedom of the residual variance."""
    names = tuple(names)
    m = len(names)

    def unpack(x):
        vals = {k: priors[k] * float(np.exp(x[i])) for i, k in enumerate(names)}
        return vals, np.asarray(x[m:], dtype=float)

    def fun(x):
        v, nu = unpack(x)
        return residuals(v, nu)

    x0 = np.concatenate([np.zeros(m), np.zeros(n_nuisance) if nuisance0 is None else
                         np.asarray(nuisance0, dtype=float)])
    sol = least_squares(fun, x0, method="lm", x_scale="jac", diff_step=1e-4,
                        xtol=1e-8, ftol=1e-8, gtol=1e-8, max_nfev=max_nfev)
    r = sol.fun
    n = r.size
    dof = max(1, n - sol.x.size - profiled)
    s2 = float(r @ r) / dof
    J = sol.jac
    cov = np.linalg.pinv(J.T @ J) * s2
    vals, nu = unpack(sol.x)
    sig = {k: vals[k] * float(np.sqrt(max(cov[i, i], 0.0))) for i, k in enumerate(names)}
    return FitResult(names, vals, sig, nu, float(np.sqrt(float(r @ r) / n)), n, float(sol.cost))
