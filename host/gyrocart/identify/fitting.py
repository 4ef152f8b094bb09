"""Least squares with uncertainties: the one fitting routine every experiment uses.

The parameters are fitted as p = log(value / prior): every value stays positive and
the steps are relative, whatever the value's size.  Nuisance parameters (offsets, initial
states) are fitted on their own linear scale.

Uncertainty.  The textbook covariance (J^T J)^-1 s^2 (J the Jacobian at the optimum,
s^2 = sum(r^2) / (n - m) the residual variance) treats the residuals as independent.  They
are not: quantization of a slowly moving encoder, and whatever the model leaves out (a cart
is never exactly the model), make neighbouring residuals alike, and the textbook sigma then
too small, by about the square root of the residuals' correlation length.  So the
covariance is the cluster-robust ("sandwich") one,
    B^-1 (sum over blocks of s_b s_b^T) B^-1 G/(G-1),   B = J^T J,  s_b = J_b^T r_b,
over G blocks of consecutive residuals, each block long compared with the correlation
length measured on the residuals themselves (correlation_length: the integrated
autocorrelation time, windowed as Sokal's; the longest of the residuals' and of each
global parameter's gradient terms J_ij r_i, which is what the sum above adds up),
BLOCK_TAUS of them; a block never spans two
recordings (the caller says which residuals form one recording in time order: `segments`).
Parameters that act on one recording only (its initial state, its offset) are profiled
out first (the global parameters' Jacobian is projected, recording by recording, off the
local ones'), so that the blocks need only outnumber the global parameters.  Each value's
sigma is the larger of the textbook and the robust one (and, should even blocks of two
correlation lengths be too few, the textbook one times sqrt(tau)).  The tests check the sigmas
against the truth, and against the spread of repeated runs (docs/identify.md, "Uncertainty").
"""

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

BLOCK_TAUS = 8       # a block of the robust covariance is this many correlation lengths long
MIN_BLOCKS = 3       # per global parameter: fewer blocks and the blocks are made shorter
SOKAL_C = 5.0        # the autocorrelation's sum is windowed at the first lag M >= C tau(M)


@dataclass
class FitResult:
    names: tuple
    values: dict          # name -> fitted value
    sigma: dict           # name -> 1-sigma
    nuisance: np.ndarray  # fitted nuisance parameters (offsets), not reported
    rms: float            # residual RMS (the unit of the residuals)
    n: int                # residuals
    cost: float
    tau: float = 1.0      # the residuals' correlation length (residuals), see correlation_length
    block: int = 0        # residuals per block of the robust covariance (0: not computed)
    cov: np.ndarray = field(default=None, repr=False)   # covariance of log(values), names' order

    def rel(self, name):
        return self.sigma[name] / abs(self.values[name])


def _runs(segments, n):
    """[index arrays]: the residuals of each recording, in order (all one if None)."""
    if segments is None:
        return [np.arange(n)]
    segments = np.asarray(segments)
    return [np.flatnonzero(segments == s) for s in np.unique(segments)]


def correlation_length(r, runs):
    """The residuals' integrated autocorrelation time tau = 1 + 2 sum_k rho(k) (in
    residuals), rho pooled over the recordings, the sum taken up to the first lag M with
    M >= SOKAL_C tau(M) (Sokal's window: beyond it the estimate is noise).  1 for white
    residuals; a block of n residuals then carries the information of n / tau independent ones."""
    r = np.asarray(r, dtype=float)
    den = sum(float(r[ix] @ r[ix]) for ix in runs)
    if den <= 0.0:
        return 1.0
    longest = max(ix.size for ix in runs)
    tau = 1.0
    for k in range(1, longest // 2):
        num = sum(float(r[ix[:-k]] @ r[ix[k:]]) for ix in runs if ix.size > k)
        tau += 2.0 * num / den
        if k >= SOKAL_C * tau:
            break
    return max(1.0, tau)


def _blocks(runs, length):
    """Cluster labels: consecutive `length` residuals within each run (a short tail joins
    the block before it)."""
    out = []
    for ix in runs:
        nb = max(1, ix.size // length)
        lab = np.minimum(np.arange(ix.size) // length, nb - 1)
        out.append((ix, lab))
    return out


def robust_cov(J, r, runs, n_global, length):
    """The cluster-robust covariance of the first n_global parameters (columns of J) with
    the other columns profiled out recording by recording; None if too few blocks."""
    Jg = J[:, :n_global].copy()
    Jl = J[:, n_global:]
    for ix in runs:
        cols = np.flatnonzero(np.any(Jl[ix] != 0.0, axis=0))
        if cols.size:
            A = Jl[np.ix_(ix, cols)]
            coef, *_ = np.linalg.lstsq(A, Jg[ix], rcond=None)
            Jg[ix] -= A @ coef
    B = Jg.T @ Jg
    Binv = np.linalg.pinv(B)
    S = np.zeros_like(B)
    G = 0
    for ix, lab in _blocks(runs, length):
        for b in range(lab.max() + 1):
            sel = ix[lab == b]
            s = Jg[sel].T @ r[sel]
            S += np.outer(s, s)
            G += 1
    if G < MIN_BLOCKS * n_global:
        return None, G
    return Binv @ S @ Binv * G / (G - 1), G


def _local_columns(J, runs):
    """Columns of J that move the residuals of a single recording only."""
    if len(runs) < 2:
        return np.zeros(J.shape[1], dtype=bool)
    touched = np.array([np.any(J[ix] != 0.0, axis=0) for ix in runs])
    return touched.sum(axis=0) == 1


def grouped_jacobian(fun, sparsity, step=1e-4):
    """A Jacobian callable for least_squares by forward differences, the columns that move
    disjoint residuals perturbed together (one evaluation of fun per group)."""
    sparsity = np.asarray(sparsity, dtype=bool)
    groups, used = [], []
    for j in range(sparsity.shape[1]):
        for g, rows in zip(groups, used):
            if not np.any(rows & sparsity[:, j]):
                g.append(j)
                rows |= sparsity[:, j]
                break
        else:
            groups.append([j])
            used.append(sparsity[:, j].copy())

    def jac(x, f0=None):
        f0 = fun(x) if f0 is None else f0
        J = np.zeros((f0.size, x.size))
        for g in groups:
            h = step * np.maximum(1.0, np.abs(x[g]))
            xp = x.copy()
            xp[g] += h
            df = fun(xp) - f0
            for j, hj in zip(g, h):
                rows = sparsity[:, j]
                J[rows, j] = df[rows] / hj
        return J
    return jac


def fit(residuals, names, priors, n_nuisance=0, nuisance0=None, max_nfev=400, profiled=0,
        segments=None, jac_sparsity=None):
    """Fit values (log-scaled around `priors`, a dict) plus n_nuisance linear-scale
    nuisance parameters.  residuals(values_dict, nuisance_array) -> 1-D array.
    `profiled`: how many further parameters the residual function eliminates itself
    (an offset per segment, set to its optimum by subtracting the mean): they count
    in the degrees of freedom of the residual variance.  `segments`: the recording of
    each residual (ints; within one, the residuals in time order), for the correlation
    length and the robust covariance (module docstring).  `jac_sparsity`: which
    residuals each parameter can move (values first, then nuisances), for a fit with
    many local nuisances (the finite differences are then taken in groups of columns
    that move disjoint residuals: grouped_jacobian).  Levenberg-Marquardt."""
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
    kw = {} if jac_sparsity is None else dict(jac=grouped_jacobian(fun, jac_sparsity))
    sol = least_squares(fun, x0, method="lm", x_scale="jac", diff_step=1e-4, xtol=1e-8, ftol=1e-8,
                        gtol=1e-8, max_nfev=max_nfev, **kw)
    r = sol.fun
    n = r.size
    dof = max(1, n - sol.x.size - profiled)
    s2 = float(r @ r) / dof
    J = sol.jac.toarray() if hasattr(sol.jac, "toarray") else np.asarray(sol.jac)
    runs = _runs(segments, n)
    # the global parameters (the values, and nuisances shared by recordings) first
    local = _local_columns(J, runs)
    local[:m] = False
    order = np.r_[np.flatnonzero(~local), np.flatnonzero(local)]
    Jo = J[:, order]
    n_glob = int((~local).sum())
    Binv = np.linalg.pinv(Jo.T @ Jo)
    cov = (Binv * s2)[:n_glob, :n_glob]
    # the correlation length that matters to the sandwich is that of each residual's
    # contribution to the gradient (J_i r_i): the residuals' own, or longer where a
    # parameter's sensitivity oscillates with them (the body's nutation)
    tau = max([correlation_length(r, runs)] + [correlation_length(Jo[:, j] * r, runs) for j in range(n_glob)])
    length = int(np.ceil(BLOCK_TAUS * tau))
    shortest = max(1, int(np.ceil(2 * tau)))
    robust, used = None, 0
    while robust is None and length >= shortest:
        robust, G = robust_cov(Jo, r, runs, n_glob, length)
        used = length
        length //= 2
    if robust is not None:
        # the robust covariance, each value's variance raised to the textbook one where
        # that is larger (scaling rows and columns keeps the matrix a covariance)
        d = np.sqrt(np.maximum(np.diag(cov), np.diag(robust)) / np.maximum(np.diag(robust), 1e-300))
        cov = robust * np.outer(d, d)
    else:
        # too few blocks for the robust estimate: the textbook covariance inflated by the
        # correlation length (the variance of a mean of correlated residuals)
        cov = cov * tau
    vals, nu = unpack(sol.x)
    # order puts the values first, in their order: the top-left block is theirs
    cv = cov[:m, :m]
    sig = {k: vals[k] * float(np.sqrt(max(cv[i, i], 0.0))) for i, k in enumerate(names)}
    return FitResult(names, vals, sig, nu, float(np.sqrt(float(r @ r) / n)), n, float(sol.cost),
                     tau=float(tau), block=used if robust is not None else 0, cov=cv)
