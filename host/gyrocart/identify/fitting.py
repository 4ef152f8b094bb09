"""Least squares with uncertainties: the one fitting routine every experiment uses.

The parameters are fitted as p = log(value / prior): every value stays positive and
the steps are relative, whatever the value's size.  After scipy.optimize.least_squares
converges, the covariance of p is (J^T J)^-1 s^2, J the Jacobian at the optimum and
s^2 = sum(r^2) / (n - m) the residual variance (the noise level is estimated from the
fit itself, not assumed); the standard deviation of a value is then value * sigma(p),
to first order.  That treats the residuals as independent, which quantization and
sensor noise are; but what the model leaves out (a cart is never exactly the model)
makes them correlated over a recording, and that sigma too small.  So the residuals are
also taken in groups (a pulse of the gimbal experiment, a stretch of the flywheel's) that
may be correlated arbitrarily within and are independent between: the cluster-robust
covariance B^-1 (sum over groups of J_g^T r_g r_g^T J_g) B^-1 G/(G-1), B = J^T J.  Each
value's sigma is the larger of the two (the tests check that the sigmas cover the truth).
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


def fit(residuals, names, priors, n_nuisance=0, nuisance0=None, max_nfev=400, profiled=0,
        groups=None):
    """Fit values (log-scaled around `priors`, a dict) plus n_nuisance linear-scale
    nuisance parameters.  residuals(values_dict, nuisance_array) -> 1-D array.
    `profiled`: how many further parameters the residual function eliminates itself
    (an offset per segment, set to its optimum by subtracting the mean): they count
    in the degrees of freedom of the residual variance.  `groups`: the group of each
    residual (ints), for the cluster-robust covariance (module docstring)."""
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
    Binv = np.linalg.pinv(J.T @ J)
    cov = Binv * s2
    if groups is not None:
        groups = np.asarray(groups)
        ids = np.unique(groups)
        if ids.size >= 2 * sol.x.size:
            S = np.zeros_like(Binv)
            for g in ids:
                sg = J[groups == g].T @ r[groups == g]
                S += np.outer(sg, sg)
            robust = Binv @ S @ Binv * ids.size / (ids.size - 1)
            cov = np.maximum(cov, robust)      # the diagonal is what is used
    vals, nu = unpack(sol.x)
    sig = {k: vals[k] * float(np.sqrt(max(cov[i, i], 0.0))) for i, k in enumerate(names)}
    return FitResult(names, vals, sig, nu, float(np.sqrt(float(r @ r) / n)), n, float(sol.cost))
