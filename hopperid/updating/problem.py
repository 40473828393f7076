"""The updating objective: weighted FRF residuals and their analytic Jacobian.

For each test (one or more references measured together on one frequency grid) the model
predicts the accelerometer readings through the same sensor model as the measurement
(:func:`hopperid.model.sensors.specific_force_frf`):

``H(omega) = S(s) Z(s)^-1 Q`` at ``s = i omega`` (``s = 1/tau + i omega`` for records
under an exponential window), ``S = s^2 D + T``, ``Z = C + s B + s^2 M``.

The residual of a line is ``(H_model - H_meas) / sigma`` (real and imaginary parts), with
``sigma^2`` the variance of each of ``Re H`` and ``Im H`` (``FrfEstimate.H_variance``), so
the cost is a chi-square. Parameters are log-scaled, ``theta = ln p``. Since M, B and C are
linear in every parameter, ``dH/dp_k = -G dZ_k H_q`` with ``G = S Z^-1``,
``H_q = Z^-1 Q`` and ``dZ_k = dC_k + s^2 dM_k + s dB_k``; one batched inverse per
frequency line serves the prediction and every column of the Jacobian.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import UpdateError
from hopperid.frf.estimators import coherence_variance
from hopperid.model.lagrange import Basis, LinearModel, assemble, build_basis, \
    parameter_derivative
from hopperid.model.sensors import AccelerometerMap
from hopperid.model.spec import Model
from hopperid.updating import nuisance as nz
from hopperid.updating.free import FreeParameter, free_parameters

WEIGHTINGS = ("variance", "coherence")


@dataclass(frozen=True)
class FrfTest:
    """Measured FRFs of one test and how to predict them.

    Attributes
    ----------
    name : str
        Label used in messages and reports (``"magnet"``, ``"hammer"``).
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz], ascending.
    H : ndarray, complex, shape (n_ch, n_in, n_f)
        Measured accelerometer FRFs [m/s^2 per N].
    variance : ndarray, shape (n_ch, n_in, n_f)
        Variance of each of ``Re H`` and ``Im H`` [(m/s^2 per N)^2]; ``inf`` marks a line
        without information.
    inputs : ndarray, shape (n, n_in)
        Generalized-force vector of each reference [N, N m per N].
    sensors : AccelerometerMap
        Map of the ``n_ch`` channels.
    coherence : ndarray, shape (n_ch, n_f), optional
        Multiple coherence; used by the coherence weighting and the dB error.
    n_averages : int
        Averages behind each line (used by the coherence weighting).
    decay_rad_s : float
        ``1 / tau`` of an exponential window on the records [1/s] (0 for none): the
        windowed FRF is the structure's at ``s = 1/tau + i omega``, and is predicted there.
    channel_names : tuple of str, optional
        ``"<sensor>.<axis>"`` of each channel; needed by the measurement-error model
        (:mod:`hopperid.updating.nuisance`) and to name channels in the diagnostics.
    """

    name: str
    frequency_hz: np.ndarray
    H: np.ndarray
    variance: np.ndarray
    inputs: np.ndarray
    sensors: AccelerometerMap
    coherence: np.ndarray | None = None
    n_averages: int = 1
    decay_rad_s: float = 0.0
    channel_names: tuple[str, ...] | None = None


def frf_test_from_estimate(name: str, estimate, inputs: np.ndarray,
                           sensors: AccelerometerMap,
                           variance: np.ndarray | None = None,
                           channel_names: Sequence[str] | None = None) -> FrfTest:
    """Build an :class:`FrfTest` from an :class:`hopperid.frf.FrfEstimate`.

    ``variance`` replaces the estimate's ``H_variance`` (e.g. a smoothed one); an
    exponential window becomes the test's ``decay_rad_s``.

    Parameters
    ----------
    name : str
        Test name.
    estimate : FrfEstimate
        Accelerometer FRFs [m/s^2 per N], ``H[channel, reference, frequency]``.
    inputs : ndarray, shape (n, n_ref)
        Generalized-force vectors of the references.
    sensors : AccelerometerMap
        The channels' model map.
    variance : ndarray, optional
        Replaces the estimate's ``H_variance``.
    channel_names : sequence of str, optional
        Names of the channels (rows of H).
    """
    tau = estimate.exponential_window_tau_s
    variance = estimate.H_variance if variance is None else variance
    return FrfTest(name, estimate.frequency_hz, estimate.H, variance,
                   np.asarray(inputs, float).reshape(-1, estimate.n_inputs), sensors,
                   estimate.coherence, int(estimate.n_averages),
                   1.0 / tau if tau is not None and np.isfinite(tau) else 0.0,
                   None if channel_names is None else tuple(channel_names))


@dataclass(frozen=True)
class LineArrays:
    """Band-limited, precomputed arrays of one test (lines ``f`` first for batching)."""

    name: str
    frequency_hz: np.ndarray        # (n_f,)
    omega: np.ndarray               # (n_f,)
    s: np.ndarray                   # (n_f,) Laplace variable decay + i omega [1/s]
    H: np.ndarray                   # (n_f, n_ch, n_in)
    weight: np.ndarray              # (n_f, n_ch, n_in) = 1 / sigma, 0 where no information
    coherence: np.ndarray           # (n_f, n_ch, n_in) weight of the dB error in [0, 1]
    D: np.ndarray                   # (n_ch, n) sensor map S = s^2 D + T: displacement
    T: np.ndarray                   # (n_ch, n) and tilt (gravity) parts
    Q: np.ndarray                   # (n, n_in)
    channel_names: tuple[str, ...] = ()
    sigma2: np.ndarray | None = None  # (n_f, n_ch, n_in) noise variance (before any floor)


@dataclass(frozen=True)
class UpdateProblem:
    """Everything the objective needs; built by :func:`build_problem`.

    Attributes
    ----------
    model : Model
        The starting (nominal) model.
    basis : Basis
    free : tuple of FreeParameter
    tests : tuple of LineArrays
    band_hz : (float, float)
    weighting : str
    regularization : float
        Tikhonov weight on ``theta - theta_0`` (per unit log change).
    lm0 : LinearModel
        The starting model's matrices.
    dM, dB, dC : ndarray, shape (n_p, n, n)
        Exact derivatives with respect to each free parameter.
    nuisance : NuisanceLayout or None
        Channel gains and sensor delays estimated with the parameters
        (:mod:`hopperid.updating.nuisance`); ``theta`` is then ``ln p`` followed by them.
    """

    model: Model
    basis: Basis
    free: tuple[FreeParameter, ...]
    tests: tuple[LineArrays, ...]
    band_hz: tuple[float, float]
    weighting: str
    regularization: float
    lm0: LinearModel
    dM: np.ndarray
    dB: np.ndarray
    dC: np.ndarray
    nuisance: nz.NuisanceLayout | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """Free parameter names, in column order."""
        return tuple(p.name for p in self.free)

    @property
    def n_nuisance(self) -> int:
        """Number of nuisance parameters after the structural ones in ``theta``."""
        return 0 if self.nuisance is None else self.nuisance.size

    @property
    def theta0(self) -> np.ndarray:
        """Starting ``theta``: ``ln p`` then zero gains and delays, shape (n_p + n_nuisance,)."""
        return np.concatenate([np.log([p.initial for p in self.free]),
                               np.zeros(self.n_nuisance)])


def _check_test(test: FrfTest, n: int) -> None:
    f, h = np.asarray(test.frequency_hz), np.asarray(test.H)
    n_ch = test.sensors.displacement.shape[0]
    if h.ndim != 3 or h.shape[2] != f.size or h.shape[0] != n_ch:
        raise UpdateError(f"test {test.name!r}: H must be [channel, input, frequency] with "
                          f"{n_ch} channels and {f.size} lines; got {h.shape}")
    if np.shape(test.variance) != h.shape:
        raise UpdateError(f"test {test.name!r}: variance {np.shape(test.variance)} must "
                          f"match H {h.shape}")
    if np.shape(test.inputs) != (n, h.shape[1]):
        raise UpdateError(f"test {test.name!r}: inputs {np.shape(test.inputs)} must be "
                          f"({n}, {h.shape[1]}) generalized-force vectors")
    if f.size and np.any(np.diff(f) <= 0):
        raise UpdateError(f"test {test.name!r}: frequency_hz must be ascending")
    if not np.all(np.isfinite(h)):
        raise UpdateError(f"test {test.name!r}: H holds non-finite values")


def _sigma2(test: FrfTest, weighting: str) -> np.ndarray:
    h = np.asarray(test.H)
    if weighting == "variance":
        return np.asarray(test.variance, float)
    if test.coherence is None:
        raise UpdateError(f"test {test.name!r}: coherence weighting needs a coherence")
    if test.n_averages <= h.shape[1]:
        raise UpdateError(f"test {test.name!r}: coherence weighting needs n_averages > "
                          f"{h.shape[1]} inputs (got {test.n_averages})")
    g2 = np.asarray(test.coherence, float)[:, None, :]
    return coherence_variance(h, g2, test.n_averages, n_inputs=h.shape[1])


def _arrays(test: FrfTest, band: tuple[float, float], weighting: str) -> LineArrays:
    f = np.asarray(test.frequency_hz, float)
    keep = (f >= band[0]) & (f <= band[1])
    if not np.any(keep):
        raise UpdateError(f"band {band[0]:g}-{band[1]:g} Hz holds no line of test "
                          f"{test.name!r} ({f.min():g}-{f.max():g} Hz)")
    sigma2 = _sigma2(test, weighting)[..., keep]
    if not np.all(sigma2 > 0):
        raise UpdateError(f"test {test.name!r}: variance must be > 0 (inf for no information)")
    weight = 1.0 / np.sqrt(sigma2)
    h = np.asarray(test.H)[..., keep]
    if test.coherence is not None:
        coh = np.broadcast_to(np.asarray(test.coherence, float)[:, None, keep], h.shape)
    else:   # a coherence-like SNR weight from the variance
        coh = np.abs(h) ** 2 / (np.abs(h) ** 2 + 2.0 * np.where(weight > 0, sigma2, np.inf))
    omega = 2 * np.pi * f[keep]
    lap = float(test.decay_rad_s) + 1j * omega
    names = test.channel_names or tuple(f"channel {k}" for k in range(h.shape[0]))
    return LineArrays(test.name, f[keep], omega, lap, np.moveaxis(h, -1, 0),
                      np.moveaxis(weight, -1, 0), np.moveaxis(coh, -1, 0),
                      np.asarray(test.sensors.displacement, float),
                      np.asarray(test.sensors.tilt, float), np.asarray(test.inputs, float),
                      tuple(names), np.moveaxis(sigma2, -1, 0))


def build_problem(model: Model, tests: Sequence[FrfTest], free: Sequence,
                  band_hz: tuple[float, float] | None = None, weighting: str = "variance",
                  regularization: float = 0.0, basis: Basis | None = None,
                  tolerances: Mapping[str, nz.Tolerance] | None | bool = None
                  ) -> UpdateProblem:
    """Validate the inputs of an update and precompute everything the objective needs.

    Parameters
    ----------
    model : Model
        Starting (nominal) model.
    tests : sequence of FrfTest
        Measured FRFs; each may have its own frequency grid and references.
    free : sequence of str, mapping or FreeParameter
        Free parameters (see :func:`hopperid.updating.free.free_parameters`).
    band_hz : (float, float), optional
        Fitted band [Hz]; every line of every test by default.
    weighting : {"variance", "coherence"}
        ``sigma^2`` from the FRF variance, or from the coherence (random error of ``|H|``).
    regularization : float
        Tikhonov weight ``alpha``: adds ``alpha (theta - theta_0)`` to the residuals.
    basis : Basis, optional
        :func:`build_basis` of ``model``.
    tolerances : mapping of sensor name to Tolerance, True, or None
        Estimate each channel's gain and each sensor's delay (a mapping: with these prior
        tolerances; True: the defaults of :mod:`hopperid.updating.nuisance`); every test
        must then name its channels. None or False: the channels are taken as exact.

    Raises
    ------
    UpdateError
        Malformed tests, a band outside the data, an unknown weighting.
    ParameterError
        Invalid free parameters.
    """
    if weighting not in WEIGHTINGS:
        raise UpdateError(f"{weighting=} must be one of {', '.join(WEIGHTINGS)}")
    if not tests:
        raise UpdateError("no tests given: an update needs measured FRFs")
    if regularization < 0:
        raise UpdateError(f"{regularization=} must be >= 0")
    params = (tuple(free) if all(isinstance(p, FreeParameter) for p in free)
              else free_parameters(model, free))
    basis = build_basis(model) if basis is None else basis
    n = len(basis.chain.coordinates)
    for test in tests:
        _check_test(test, n)
    if band_hz is None:
        band_hz = (min(float(np.min(t.frequency_hz)) for t in tests),
                   max(float(np.max(t.frequency_hz)) for t in tests))
    band = (float(min(band_hz)), float(max(band_hz)))
    arrays = tuple(_arrays(t, band, weighting) for t in tests)
    derivs = [parameter_derivative(model, basis, p.name) for p in params]
    dm, db, dc = (np.array([d[k] for d in derivs]) for k in range(3))
    lay = None
    if tolerances is not None and tolerances is not False:
        if any(t.channel_names is None for t in tests):
            raise UpdateError("the measurement-error model needs every test's channel_names")
        lay = nz.layout([t.channel_names for t in tests],
                        None if tolerances is True else tolerances)
    return UpdateProblem(model, basis, params, arrays, band, weighting, float(regularization),
                         assemble(model, basis), dm, db, dc, lay)


def reparametrized(problem: UpdateProblem, model: Model, free: Sequence) -> UpdateProblem:
    """``problem``'s lines, weights and nuisance terms with other free parameters of
    ``model`` (e.g. the fitted model and parameters that are not free yet; each column on
    its own, so overlapping candidates are allowed)."""
    params = tuple(free_parameters(model, [name])[0] for name in free)
    derivs = [parameter_derivative(model, problem.basis, p.name) for p in params]
    dm, db, dc = (np.array([d[k] for d in derivs]) for k in range(3))
    return UpdateProblem(model, problem.basis, params, problem.tests, problem.band_hz,
                         problem.weighting, 0.0, assemble(model, problem.basis), dm, db, dc,
                         problem.nuisance)


def linear_model(problem: UpdateProblem, theta: np.ndarray) -> LinearModel:
    """M, B, C at ``theta = ln p`` (exact: the matrices are linear in every parameter)."""
    n_p = len(problem.free)
    dp = np.exp(np.asarray(theta)[:n_p]) - np.exp(problem.theta0[:n_p])
    lm = problem.lm0
    return LinearModel(lm.coordinates, lm.M + np.tensordot(dp, problem.dM, 1),
                       lm.B + np.tensordot(dp, problem.dB, 1),
                       lm.C + np.tensordot(dp, problem.dC, 1))


#: What :func:`predict` returns for one test: ``H[f, ch, in]``, ``Z^-1[f, n, n]`` and
#: ``H_q[f, n, in]``.
Prediction = tuple[np.ndarray, np.ndarray, np.ndarray]


def predict(lm: LinearModel, arrays: LineArrays) -> Prediction:
    """Predicted FRFs ``H[f, ch, in] = S Z^-1 Q``, with ``Z^-1`` (one batched inverse over
    every line, reused by the Jacobian) and ``H_q = Z^-1 Q``."""
    s = arrays.s[:, None, None]
    zinv = np.linalg.inv(lm.C[None] + s * (lm.B[None] + s * lm.M[None]))
    hq = zinv @ arrays.Q
    return _sensed(arrays, hq), zinv, hq


def _sensed(arrays: LineArrays, x: np.ndarray) -> np.ndarray:
    """``S x = s^2 D x + T x`` at every line, ``x[f, n, k]`` -> ``[f, n_ch, k]`` (one real
    product of ``[D; T]`` on the real view of ``x``: D and T are real)."""
    xr = np.ascontiguousarray(x).view(float)
    n_ch = arrays.D.shape[0]
    both = (np.vstack([arrays.D, arrays.T]) @ xr).view(complex)
    return (arrays.s ** 2)[:, None, None] * both[:, :n_ch] + both[:, n_ch:]


def parameter_jacobian(problem: UpdateProblem, arrays: LineArrays, zinv: np.ndarray,
                       hq: np.ndarray, p: np.ndarray, factor: np.ndarray) -> np.ndarray:
    """``dH/dtheta[f, ch, in, k] = -p_k S Z^-1 dZ_k H_q`` times ``factor[f, ch, in]`` (the
    weight and nuisance scale; ``dZ_k H_q`` of every line and parameter in three real matrix
    products).

    Parameters
    ----------
    problem : UpdateProblem
        Holds ``dM``, ``dB``, ``dC`` of the free parameters.
    arrays : LineArrays
        The test's lines and sensor maps.
    zinv, hq : ndarray
        ``Z^-1`` [(f, n, n)] and ``H_q = Z^-1 Q`` [(f, n, n_in)] from :func:`predict`.
    p : ndarray, shape (n_p,)
        Parameter values [SI] (``dH/d ln p = p dH/dp``).
    factor : ndarray, shape (f, n_ch, n_in)
        Multiplies each line's entries (weights times the nuisance scale).
    """
    n_p, n = problem.dC.shape[:2]
    n_f, n_in = hq.shape[0], hq.shape[2]
    flat = np.ascontiguousarray(np.moveaxis(hq, 1, 0).reshape(n, n_f * n_in)).view(float)

    def times(d: np.ndarray) -> np.ndarray:     # (k, n, f, in); real products (d is real)
        return (d.reshape(n_p * n, n) @ flat).view(complex).reshape(n_p, n, n_f, n_in)

    s = arrays.s[None, None, :, None]
    x = times(problem.dC) + s * (times(problem.dB) + s * times(problem.dM))
    x = x.transpose(2, 1, 3, 0).reshape(n_f, n, n_in * n_p)
    dh = _sensed(arrays, zinv @ x).reshape(n_f, arrays.D.shape[0], n_in, n_p)
    return dh * (factor[..., None] * -p)


def _put(out: np.ndarray, z: np.ndarray) -> None:
    """Real parts into ``out[0]``, imaginary parts into ``out[1]``."""
    out[0] = z.real
    out[1] = z.imag


def n_frf_residuals(problem: UpdateProblem) -> int:
    """Number of FRF residuals (real and imaginary parts of every line, channel, input)."""
    return sum(2 * a.H.size for a in problem.tests)


#: Predictions kept, the most recent last (:func:`predictions`).
KEPT_PREDICTIONS = 4
_kept: OrderedDict = OrderedDict()
_kept_lock = threading.Lock()


def _depends_on(problem: UpdateProblem) -> tuple:
    """What the predictions of ``problem`` depend on besides ``theta`` (not its weights)."""
    return (problem.lm0, problem.dM, problem.dB, problem.dC, problem.free,
            *((a.s, a.Q, a.D, a.T) for a in problem.tests))


def predictions(problem: UpdateProblem, theta: np.ndarray) -> tuple[Prediction, ...]:
    """:func:`predict` of every test at ``theta`` (before any nuisance terms), through
    which :func:`frf_residuals`, :func:`~hopperid.updating.normal.normal_equations` and
    the report predict: one evaluation's inverses serve them all at the same ``theta``
    (the solver's normal equations at a point it has just evaluated).

    The last :data:`KEPT_PREDICTIONS` are kept (read-only), by ``ln p`` and the identity of
    the arrays they depend on (which the entry holds, so no other array takes their
    identity): the stages after a fit (gross errors, the discrepancy term, the next round's
    start, the summary) predict at its ``theta`` under other weights, and share them."""
    n_p = len(problem.free)
    depends = _depends_on(problem)
    key = (np.asarray(theta, float)[:n_p].tobytes(),
           tuple(id(x) for x in (*depends[:5], *(y for t in depends[5:] for y in t))))
    with _kept_lock:
        if key in _kept:
            _kept.move_to_end(key)
            return _kept[key][1]
    lm = linear_model(problem, theta)
    out = tuple(predict(lm, arrays) for arrays in problem.tests)
    for x in (y for pred in out for y in pred):
        x.flags.writeable = False
    with _kept_lock:
        _kept[key] = (depends, out)
        while len(_kept) > KEPT_PREDICTIONS:
            _kept.popitem(last=False)
    return out


def frf_residuals(problem: UpdateProblem, theta: np.ndarray, jacobian: bool = True,
                  out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Noise-normalised FRF residuals (and their Jacobian in ``theta``) of every test.

    Parameters
    ----------
    problem : UpdateProblem
        The update's tests and free parameters.
    theta : ndarray, shape (n_p + n_nuisance,)
        ``ln p`` of the free parameters, then the nuisance terms.
    jacobian : bool
        Also return the Jacobian.
    out : ndarray, shape (m, n_p + n_nuisance), optional
        Zero-filled array the Jacobian is written into (and returned).

    Returns
    -------
    r : ndarray, shape (m,)
        ``(H_model - H_meas) / sigma``, real parts then imaginary parts, test by test.
    J : ndarray, shape (m, n_p + n_nuisance) or None
    """
    theta = np.asarray(theta, float)
    n_p = len(problem.free)
    p = np.exp(theta[:n_p])
    m = n_frf_residuals(problem)
    r = np.empty(m)
    j = None
    if jacobian:
        j = np.zeros((m, n_p + problem.n_nuisance)) if out is None else out
    at = 0
    for k, (arrays, (h, zinv, hq)) in enumerate(zip(problem.tests, predictions(problem, theta))):
        rows = slice(at, at + 2 * arrays.H.size)
        at = rows.stop
        scale = (None if problem.nuisance is None else
                 nz.factor(problem.nuisance, k, arrays.omega, theta[n_p:])[..., None])
        if scale is not None:
            h = scale * h
        _put(r[rows].reshape(2, *h.shape), arrays.weight * (h - arrays.H))
        if not jacobian:
            continue
        block = j[rows].reshape(2, *h.shape, j.shape[1])
        factor = arrays.weight if scale is None else arrays.weight * scale
        _put(block[..., :n_p], parameter_jacobian(problem, arrays, zinv, hq, p, factor))
        if scale is not None:
            nz.fill_jacobian(problem.nuisance, k, arrays.omega, arrays.weight * h,
                             block[..., n_p:])
    return r, j


def predicted(problem: UpdateProblem, theta: np.ndarray) -> list[np.ndarray]:
    """The prediction ``H[f, ch, in]`` of every test at ``theta``, nuisance terms included."""
    n_p = len(problem.free)
    out = []
    for k, (arrays, (h, _, _)) in enumerate(zip(problem.tests, predictions(problem, theta))):
        if problem.nuisance is not None:
            h = h * nz.factor(problem.nuisance, k, arrays.omega, np.asarray(theta)[n_p:])[..., None]
        out.append(h)
    return out


def prior_residuals(problem: UpdateProblem,
                    theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Prior and Tikhonov residuals in ``theta`` and their (constant) Jacobian."""
    rows, r = [], []
    n_p, n_t = len(problem.free), len(problem.free) + problem.n_nuisance
    for k, par in enumerate(problem.free):
        if par.prior_mean is not None:
            s = par.prior_std / par.prior_mean
            rows.append(np.eye(n_t)[k] / s)
            r.append((theta[k] - np.log(par.prior_mean)) / s)
    if problem.regularization > 0:
        rows += list(problem.regularization * np.eye(n_t)[:n_p])
        r += list(problem.regularization * (theta[:n_p] - problem.theta0[:n_p]))
    if problem.nuisance is not None:
        rn, jn = nz.prior_rows(problem.nuisance, np.asarray(theta)[n_p:])
        rows += list(np.hstack([np.zeros((len(rn), n_p)), jn]))
        r += list(rn)
    return np.array(r, float), np.array(rows, float).reshape(-1, n_t)


def residuals(problem: UpdateProblem, theta: np.ndarray,
              jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Every residual (FRFs, then priors and regularization) and its Jacobian.

    Parameters
    ----------
    problem : UpdateProblem
        The update's tests, priors and regularization.
    theta : ndarray, shape (n_p + n_nuisance,)
        ``ln p`` of the free parameters, then the nuisance terms.
    jacobian : bool
        Also return the Jacobian.
    """
    rp, jp = prior_residuals(problem, theta)
    m = n_frf_residuals(problem)
    j = None
    if jacobian:            # one array: the FRF rows written in place, then the priors'
        j = np.zeros((m + len(rp), len(problem.free) + problem.n_nuisance))
        j[m:] = jp
    r, _ = frf_residuals(problem, theta, jacobian, None if j is None else j[:m])
    return np.concatenate([r, rp]), j
