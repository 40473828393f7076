"""What the tests determine: a sensitivity SVD of the weighted, log-scaled Jacobian.

Criterion (documented, used by every report)
--------------------------------------------
``J`` is the Jacobian of the noise-normalised FRF residuals in ``theta = ln p`` (priors and
regularization left out: the question is what the *data* determine), ``s^2`` the residual
variance of the fit, ``J = U S V^T``. A direction ``v_k`` (a combination of relative
parameter changes) is

1. **not in the model** if M, B and C do not depend on it at all (the nullspace of the
   stacked, scaled ``p_k dM_k, p_k dB_k, p_k dC_k``): no FRF of any test can determine it;
2. **not excited** if ``S_k / S_0 < rtol`` (default 1e-7) but the model does depend on it:
   the references used do not excite, or the sensors do not see, the motion it governs;
3. **weakly determined** if its standard deviation ``s / S_k`` (a relative change) exceeds
   ``max_relative_std`` (default 5 %), or half the prior's standard deviation along
   ``v_k`` when priors cover it (the data must at least halve the prior uncertainty).

Each class is turned into sparse, named combinations (a reduced row echelon basis) with
the reason and the test that would determine them, found from the modes each combination
governs (their eigenvalue sensitivity) and those modes' dominant coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.updating.explain import explain
from hopperid.updating.problem import UpdateProblem, linear_model

#: Relative singular value under which a direction counts as not seen by the data.
RTOL = 1e-7
#: Relative standard deviation above which a combination counts as undetermined.
MAX_RELATIVE_STD = 0.05


@dataclass(frozen=True)
class Combination:
    """A parameter, or combination of relative changes, that the data do not determine.

    Attributes
    ----------
    parameters : tuple of str
    coefficients : tuple of float
        Weights on ``delta ln p`` (largest magnitude 1).
    label : str
        ``"support.c_y"`` or ``"support.1.c_x - support.3.c_x"``.
    kind : {"model", "unexcited", "weak"}
        See the module docstring.
    relative_std : float
        Standard deviation of the combination from the data (a relative change; ``inf``
        when the data carry no information on it).
    reason, remedy, statement : str
        Why it is not determined, the test that would determine it, and both in one line.
    """

    parameters: tuple[str, ...]
    coefficients: tuple[float, ...]
    label: str
    kind: str
    relative_std: float
    reason: str
    remedy: str
    statement: str


@dataclass(frozen=True)
class IdentifiabilityReport:
    """Sensitivity SVD and the undetermined parameters and combinations, by name.

    Attributes
    ----------
    names : tuple of str
    singular_values : ndarray, shape (n_p,)
        Of the weighted, log-scaled Jacobian, descending.
    directions : ndarray, shape (n_p, n_p)
        Right singular vectors (columns), in ``theta = ln p``.
    relative_std : ndarray, shape (n_p,)
        ``s / S_k`` of each direction (inf below ``rtol``).
    determined : tuple of bool
        Per parameter: its own relative std <= ``max_relative_std``.
    undetermined : tuple of Combination
    rank : int
        Number of determined directions.
    rtol, max_relative_std : float
        The criterion's thresholds.
    statement : str
    """

    names: tuple[str, ...]
    singular_values: np.ndarray
    directions: np.ndarray
    relative_std: np.ndarray
    determined: tuple[bool, ...]
    undetermined: tuple[Combination, ...]
    rank: int
    rtol: float
    max_relative_std: float
    statement: str


def _null_basis(a: np.ndarray, rtol: float) -> np.ndarray:
    _, s, vt = np.linalg.svd(a, full_matrices=True)
    s = np.concatenate([s, np.zeros(vt.shape[0] - len(s))])
    return vt[s <= rtol * max(s[0], np.finfo(float).tiny)].T


def model_nullspace(problem: UpdateProblem, theta: np.ndarray) -> np.ndarray:
    """Combinations of ``delta ln p`` that leave M, B and C unchanged, (n_p, d)."""
    p = np.exp(theta)
    blocks = []
    for d, ref in ((problem.dM, problem.lm0.M), (problem.dB, problem.lm0.B),
                   (problem.dC, problem.lm0.C)):
        scale = np.linalg.norm(ref) or 1.0
        blocks.append((d * p[:, None, None]).reshape(len(p), -1).T / scale)
    return _null_basis(np.vstack(blocks), 1e-9)


def _orth_complement(basis: np.ndarray, within: np.ndarray) -> np.ndarray:
    if basis.shape[1] == 0 or within.shape[1] == 0:
        return within
    projected = within - basis @ (basis.T @ within)
    u, s, _ = np.linalg.svd(projected, full_matrices=False)
    return u[:, s > 1e-6]


def sparse_combinations(basis: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """Rows spanning the columns of ``basis`` with as few parameters each as possible.

    A reduced row echelon form of ``basis.T`` with column pivoting; each row is scaled to a
    largest magnitude of 1, its first coefficient positive. Shape (d, n_p).
    """
    rows = basis.T.copy()
    d = rows.shape[0]
    used: list[int] = []
    for r in range(d):
        mags = np.abs(rows[r:]).max(axis=0)
        mags[used] = 0.0
        col = int(np.argmax(mags))
        piv = r + int(np.argmax(np.abs(rows[r:, col])))
        rows[[r, piv]] = rows[[piv, r]]
        rows[r] /= rows[r, col]
        for k in range(d):
            if k != r:
                rows[k] -= rows[k, col] * rows[r]
        used.append(col)
    rows[np.abs(rows) < tol] = 0.0
    big = np.abs(rows).max(axis=1)
    first = rows[np.arange(d), np.argmax(rows != 0.0, axis=1)]
    return rows * (np.sign(first) / big)[:, None]


def label(names: tuple[str, ...], coefficients: np.ndarray) -> str:
    """``"a - b"`` style label of a combination of relative changes."""
    parts = []
    for name, c in zip(names, coefficients):
        if c == 0.0:
            continue
        sign = "-" if c < 0 else "+"
        mag = "" if abs(abs(c) - 1.0) < 5e-3 else f"{abs(c):.3g} "
        parts.append(f"{sign} {mag}{name}")
    text = " ".join(parts)
    return text[2:] if text.startswith("+ ") else text


def _prior_precision(problem: UpdateProblem) -> np.ndarray:
    prec = np.zeros(len(problem.free))
    for k, par in enumerate(problem.free):
        if par.prior_mean is not None:
            prec[k] = (par.prior_mean / par.prior_std) ** 2
    return prec


def _classify(problem: UpdateProblem, theta: np.ndarray, s: np.ndarray, vt: np.ndarray,
              sigma: np.ndarray, rtol: float, max_std: float) -> dict[str, np.ndarray]:
    """Orthonormal bases (n_p, d) of the model, unexcited and weak directions."""
    nullm = model_nullspace(problem, theta)
    small = s <= rtol * s[0]
    unexcited = _orth_complement(nullm, vt[small].T)
    prec = _prior_precision(problem)
    tau = np.full(len(s), max_std)
    covered = (vt ** 2) @ prec
    tau = np.where(covered > 0, np.minimum(tau, 0.5 / np.sqrt(np.maximum(covered, 1e-300))),
                   tau)
    weak = vt[(~small) & (sigma > tau)].T
    return {"model": nullm, "unexcited": unexcited, "weak": weak}


def _combinations(problem: UpdateProblem, theta: np.ndarray, basis: np.ndarray, kind: str,
                  cov_dirs: tuple[np.ndarray, np.ndarray]) -> list[Combination]:
    if basis.shape[1] == 0:
        return []
    lm = linear_model(problem, theta)
    names = problem.names
    out = []
    vt, sigma = cov_dirs
    for row in sparse_combinations(basis):
        idx = np.flatnonzero(row)
        v = row / np.linalg.norm(row)
        proj = vt @ v
        std = (float("inf") if kind != "weak"
               else float(np.sqrt(np.sum((proj * sigma) ** 2))))
        elements = sorted({names[i].rsplit(".", 1)[0] for i in idx})
        reason, remedy = explain(problem, lm, theta, v, kind, elements)
        text = label(names, row)
        statement = f"{text}: {reason}; {remedy} would determine it"
        out.append(Combination(tuple(names[i] for i in idx), tuple(float(row[i]) for i in idx),
                               text, kind, std, reason, remedy, statement))
    return _merge_singles(out)


def _merge_singles(combos: list[Combination]) -> list[Combination]:
    """Join single-parameter entries that share a reason into one statement."""
    merged: list[Combination] = []
    for c in combos:
        twin = next((m for m in merged if len(c.parameters) == 1 and m.reason == c.reason
                     and all(len(p.split(".")) == len(c.parameters[0].split("."))
                             for p in m.parameters) and m.kind == c.kind
                     and len(m.coefficients) == len(m.parameters)
                     and m.label == ", ".join(m.parameters)), None)
        if twin is None:
            if len(c.parameters) == 1:
                c = Combination(c.parameters, c.coefficients, c.parameters[0], c.kind,
                                c.relative_std, c.reason, c.remedy,
                                f"{c.parameters[0]}: {c.reason}; {c.remedy} would "
                                "determine it")
            merged.append(c)
            continue
        params = twin.parameters + c.parameters
        text = ", ".join(params)
        merged[merged.index(twin)] = Combination(
            params, twin.coefficients + c.coefficients, text, c.kind,
            max(twin.relative_std, c.relative_std), c.reason, c.remedy,
            f"{text}: {c.reason}; {c.remedy} would determine them")
    return merged


def assess_identifiability(problem: UpdateProblem, theta: np.ndarray, jacobian: np.ndarray,
                           residual_variance: float = 1.0, rtol: float = RTOL,
                           max_relative_std: float = MAX_RELATIVE_STD
                           ) -> IdentifiabilityReport:
    """Name the parameters and combinations the data do not determine (module docstring).

    Parameters
    ----------
    problem : UpdateProblem
    theta : ndarray, shape (n_p,)
        ``ln p`` at which to assess (the fitted values).
    jacobian : ndarray, shape (m, n_p)
        Jacobian of the noise-normalised FRF residuals in ``theta`` (no prior rows).
    residual_variance : float
        ``s^2`` of the fit (1 for correctly weighted residuals).
    rtol, max_relative_std : float
        Thresholds of the criterion.
    """
    _, s, vt = np.linalg.svd(jacobian, full_matrices=False)
    s = np.where(np.isfinite(s), s, 0.0)
    scale = np.sqrt(max(residual_variance, 0.0))
    sigma = np.where(s > rtol * s[0], scale / np.where(s > 0, s, 1.0), np.inf)
    bases = _classify(problem, theta, s, vt, sigma, rtol, max_relative_std)
    combos = []
    for kind in ("model", "unexcited", "weak"):
        combos += _combinations(problem, theta, bases[kind], kind, (vt, sigma))
    finite = np.isfinite(sigma)
    std_par = np.sqrt(((vt.T[:, finite] * sigma[finite]) ** 2).sum(axis=1))
    std_par[np.linalg.norm(vt.T[:, ~finite], axis=1) > 1e-6] = np.inf
    determined = tuple(bool(x <= max_relative_std) for x in std_par)
    rank = int(np.sum(sigma <= max_relative_std))
    if combos:
        statement = ("The tests do not determine: " + "; ".join(c.statement for c in combos)
                     + ".")
    else:
        which = ("the free parameter" if len(s) == 1 else
                 "both free parameters" if len(s) == 2 else f"all {len(s)} free parameters")
        each = "" if len(s) == 1 else "each "
        statement = (f"The tests determine {which} ({each}to better than "
                     f"{100 * max_relative_std:g} %).")
    return IdentifiabilityReport(problem.names, s, vt.T, sigma, determined, tuple(combos),
                                 rank, rtol, max_relative_std, statement)
