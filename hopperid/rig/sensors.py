"""The virtual DAQ chain: noise, anti-alias filter and decimation, clipping, quantization,
dropped messages and clock offsets.

What a sample goes through, in order (every channel, force sensors included, so that
FRFs between any two channels see the same filter and stay unbiased):

1. the true signal on the oversampled grid (``oversample`` x the output rate);
2. plus white Gaussian sensor noise of density ``noise_density`` [unit/sqrt(Hz)]
   (per-sample standard deviation ``noise_density * sqrt(fs_high / 2)``);
3. a linear-phase (symmetric) Kaiser-window FIR low-pass, passband to 0.4 x the output
   rate, stopband from 0.5 x (``attenuation_db`` down), evaluated only at the output
   samples (polyphase decimation, the phases' convolutions by FFT: :func:`decimate`). It
   is causal, like a DAQ's
   decimation filter; its group delay of ``(taps - 1) / 2`` fast samples is a whole number
   of output samples and is compensated by the stamps, as a DAQ does (the rig simulates
   that long before the first and after the last stamp);
4. clipping at +-full scale and rounding to the LSB ``2 full_scale / 2^bits`` (codes
   ``-2^(bits-1) .. +2^(bits-1)``, so a clipped sample reads exactly +-full scale and the
   ingest checks, given the full scale, count it);
5. messages dropped at random (interior samples only, so every drop leaves a gap in the
   stamps) and a constant clock offset per stream.

Lab faults (:class:`LabFaults`, none by default) act before step 2: a mounting offset moves
the sensor on its body, a panel resonance filters one axis (:func:`panel_filter`), a
sensitivity error scales a channel and a DAQ delay shifts a sensor's stream
(:func:`fractional_delay`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.fft
import scipy.signal

G_M_S2 = 9.80665


@dataclass(frozen=True)
class ChannelSpec:
    """The DAQ settings of one kind of channel.

    Attributes
    ----------
    noise_density : float
        White noise density [unit/sqrt(Hz)] (m/s^2, rad/s or N per sqrt(Hz)).
    full_scale : float
        Range +-full scale [unit].
    bits : int
        ADC resolution; 0 leaves the values unquantized (and unclipped).
    """

    noise_density: float
    full_scale: float
    bits: int

    def __post_init__(self) -> None:
        if self.noise_density < 0 or self.full_scale <= 0 or self.bits < 0:
            raise ValueError(f"{self}: noise_density must be >= 0, full_scale > 0, bits >= 0")

    @property
    def lsb(self) -> float:
        """Quantization step [unit] (0 when unquantized)."""
        return 2.0 * self.full_scale / 2 ** self.bits if self.bits else 0.0


#: Defaults: a MEMS accelerometer (+-16 g, 16 bit, 300 ug/sqrt(Hz)), its gyro
#: (+-500 deg/s, 16 bit, 0.005 deg/s/sqrt(Hz)) and a 24-bit force channel (+-1 kN,
#: 0.5 mN/sqrt(Hz)).
ACCELEROMETER = ChannelSpec(300e-6, 16 * G_M_S2, 16)
GYRO = ChannelSpec(np.deg2rad(0.005), np.deg2rad(500.0), 16)
FORCE = ChannelSpec(5e-4, 1000.0, 24)
NOISELESS = ChannelSpec(0.0, 1e9, 0)


@dataclass(frozen=True)
class AntiAlias:
    """The decimation filter.

    Attributes
    ----------
    taps : ndarray, shape (2 delay + 1,)
        Symmetric FIR coefficients (unit DC gain).
    oversample : int
        Fast samples per output sample.
    delay : int
        Group delay [fast samples], a multiple of ``oversample``.
    """

    taps: np.ndarray
    oversample: int
    delay: int


def anti_alias_filter(oversample: int, attenuation_db: float = 100.0,
                      passband: float = 0.4, stopband: float = 0.5) -> AntiAlias:
    """Design the linear-phase decimation low-pass for ``oversample`` x decimation.

    Parameters
    ----------
    oversample : int
        Decimation factor (>= 1; 1 gives a pass-through filter of one tap).
    attenuation_db : float
        Stopband attenuation [dB].
    passband, stopband : float
        Edges as fractions of the output rate.
    """
    if oversample < 1:
        raise ValueError(f"{oversample=} must be >= 1")
    if oversample == 1:
        return AntiAlias(np.ones(1), 1, 0)
    nyquist_fast = 0.5 * oversample          # in units of the output rate
    numtaps, beta = scipy.signal.kaiserord(attenuation_db, (stopband - passband) / nyquist_fast)
    delay = int(np.ceil((numtaps - 1) / 2 / oversample)) * oversample
    taps = scipy.signal.firwin(2 * delay + 1, 0.5 * (passband + stopband) / nyquist_fast,
                               window=("kaiser", beta))
    return AntiAlias(taps / taps.sum(), oversample, delay)


def fast_sample_count(n_out: int, aa: AntiAlias) -> int:
    """Fast samples needed for ``n_out`` output samples (delay before and after)."""
    return (n_out - 1) * aa.oversample + 2 * aa.delay + 1


def decimate(fast: np.ndarray, aa: AntiAlias, n_out: int) -> np.ndarray:
    """Filter and decimate ``fast[channel, fast_sample]`` to ``(channel, n_out)``.

    Fast sample ``i`` is at time ``(i - delay) / fs_fast``; output sample ``k`` is the
    filter output centred on time ``k / fs_out``:
    ``y[k] = sum_i taps[i] fast[2 delay + k oversample - i]``.

    Polyphase: with ``D = oversample``, phase ``r`` of the taps (``taps[j D + r]``) meets
    phase ``r`` of the samples (``fast[m D - r]``) in one convolution at the output rate;
    the ``D`` convolutions are done by real FFTs of about ``n_out`` points and their spectra
    summed before the one inverse (a fifth of the direct sum's work at 265 taps, the same
    values to rounding, about 1e-15 of the signal's size).
    """
    x = np.atleast_2d(fast)
    if x.shape[1] != fast_sample_count(n_out, aa):
        raise ValueError(f"{x.shape[1]} fast samples; {fast_sample_count(n_out, aa)} needed")
    d, lead = aa.oversample, 2 * aa.delay // aa.oversample
    if d == 1:
        return aa.taps[0] * np.asarray(x, dtype=float)
    size = scipy.fft.next_fast_len(n_out + lead, real=True)
    # z[c, q, m] = fast[c, m D + q - (D - 1)] (zero outside): sample phase D - 1 - q
    z = np.zeros((x.shape[0], size * d))
    z[:, d - 1:d - 1 + x.shape[1]] = x
    z = z.reshape(x.shape[0], size, d).transpose(0, 2, 1)
    # h[q, j] = taps[j D + D - 1 - q]: the taps' phase that meets sample phase D - 1 - q
    h = np.zeros((lead + 1) * d)
    h[:aa.taps.size] = aa.taps
    h = h.reshape(lead + 1, d)[:, ::-1].T
    spectrum = np.einsum("cqf,qf->cf", scipy.fft.rfft(z, axis=2), scipy.fft.rfft(h, size, axis=1))
    return scipy.fft.irfft(spectrum, size, axis=1)[:, lead:lead + n_out]


def add_noise(fast: np.ndarray, noise_density: np.ndarray, fast_rate_hz: float,
              rng: np.random.Generator) -> np.ndarray:
    """``fast`` plus white noise of ``noise_density[channel]`` [unit/sqrt(Hz)]."""
    sigma = np.asarray(noise_density, float) * np.sqrt(fast_rate_hz / 2.0)
    if not np.any(sigma):
        return np.array(fast, dtype=float)
    noise = rng.standard_normal(fast.shape)
    noise *= sigma[:, None]
    noise += fast
    return noise


def quantize(values: np.ndarray, full_scale: np.ndarray, bits: np.ndarray) -> np.ndarray:
    """Clip to +-full scale and round to the LSB, per channel (bits 0: unchanged)."""
    out = np.array(values, dtype=float)
    for c, (fs, b) in enumerate(zip(np.broadcast_to(full_scale, len(out)),
                                     np.broadcast_to(bits, len(out)))):
        if b:
            lsb = 2.0 * fs / 2 ** int(b)
            out[c] = np.rint(np.clip(out[c], -fs, fs) / lsb) * lsb
    return out


def drop_indices(samples: int, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Sorted indices of ``round(fraction * samples)`` interior samples to drop."""
    if not 0.0 <= fraction < 1.0:
        raise ValueError(f"drop fraction {fraction=} must be in [0, 1)")
    count = int(round(fraction * samples))
    if count == 0 or samples < 3:
        return np.zeros(0, dtype=np.int64)
    return np.sort(rng.choice(np.arange(1, samples - 1), size=min(count, samples - 2),
                              replace=False)).astype(np.int64)


def stamps_ns(samples: int, rate_hz: float, start_ns: int, offset_s: float = 0.0) -> np.ndarray:
    """Nominal stamps [ns]: ``start + round(k 1e9 / rate + offset 1e9)``."""
    return start_ns + np.rint(np.arange(samples) * (1e9 / rate_hz) + offset_s * 1e9).astype(np.int64)


# ------------------------------------------------------------------ lab faults

@dataclass(frozen=True)
class PanelResonance:
    """A local panel resonance under one sensor axis: a base-excited SDOF between the
    structure and the sensor, along that axis only.

    The sensor reads the panel's absolute acceleration, the structure's through the
    transmissibility ``T(s) = (2 zeta w s + w^2) / (s^2 + 2 zeta w s + w^2)``.

    Attributes
    ----------
    channel : str
        ``"<sensor>.<x|y|z>"`` in sensor axes (e.g. ``"s3.z"``).
    frequency_hz : float
        Natural frequency of the panel [Hz].
    damping_ratio : float
    """

    channel: str
    frequency_hz: float
    damping_ratio: float = 0.02

    def __post_init__(self) -> None:
        if not (self.frequency_hz > 0 and 0 < self.damping_ratio < 1):
            raise ValueError(f"{self}: frequency_hz must be > 0 and damping_ratio in (0, 1)")


@dataclass(frozen=True)
class LabFaults:
    """The ordinary faults of a real lab's sensors (none by default).

    Attributes
    ----------
    position_offsets_m : mapping of sensor name to 3 float
        Where each sensor really is minus where the setup file says, in the hopper frame [m].
    sensitivity : mapping of channel name (``"s1.x"``) to float
        True sensitivity over the declared one (1.015: the channel reads 1.5 % high; 0.5: a
        sensitivity typed wrong; -1: a sensor mounted backwards on that axis).
    delays_s : mapping of sensor name to float
        DAQ delay of the sensor's stream relative to the force channels [s]: sample ``k``
        holds the value at ``t_k - delay``.
    panel : PanelResonance or None
    """

    position_offsets_m: dict = field(default_factory=dict)
    sensitivity: dict = field(default_factory=dict)
    delays_s: dict = field(default_factory=dict)
    panel: PanelResonance | None = None

    def __post_init__(self) -> None:
        if any(len(v) != 3 for v in self.position_offsets_m.values()):
            raise ValueError("position_offsets_m: each offset must have 3 components [m]")
        if any(not (np.isfinite(g) and g != 0) for g in self.sensitivity.values()):
            raise ValueError("sensitivity: every factor must be finite and non-zero (< 0: "
                             "the sign flipped)")
        if any(not d >= 0 for d in self.delays_s.values()):
            raise ValueError("delays_s: every delay must be >= 0 (a causal DAQ)")

    @property
    def any(self) -> bool:
        """Whether any fault is set."""
        return bool(self.position_offsets_m or self.sensitivity or self.delays_s or self.panel)


def random_lab_faults(sensors: dict[str, int], seed: int, position_std_m: float = 0.003,
                      sensitivity_std: float = 0.015, max_delay_s: float = 0.25e-3,
                      panel: PanelResonance | None = None) -> LabFaults:
    """Random faults of the given sizes (seeded).

    Parameters
    ----------
    sensors : mapping of sensor name to its number of accelerometer channels
    seed : int
    position_std_m : float
        Standard deviation of each mounting offset component [m].
    sensitivity_std : float
        Standard deviation of each channel's relative sensitivity error.
    max_delay_s : float
        Delays are uniform in ``[0, max_delay_s]`` [s], one per sensor.
    panel : PanelResonance, optional
    """
    rng = np.random.default_rng(seed)
    offsets = {s: tuple(float(v) for v in rng.normal(0.0, position_std_m, 3)) for s in sensors}
    gains = {f"{s}.{'xyz'[k]}": float(1.0 + rng.normal(0.0, sensitivity_std))
             for s, n in sensors.items() for k in range(n)}
    delays = {s: float(rng.uniform(0.0, max_delay_s)) for s in sensors}
    return LabFaults(offsets if position_std_m else {}, gains if sensitivity_std else {},
                     delays if max_delay_s else {}, panel)


def panel_filter(values: np.ndarray, panel: PanelResonance, fast_rate_hz: float) -> np.ndarray:
    """``values`` (one channel, from rest) through the panel's transmissibility.

    Bilinear transform prewarped at the panel frequency, so its resonance stays exact.
    """
    w = 2 * np.pi * panel.frequency_hz
    b, a = [2 * panel.damping_ratio * w, w * w], [1.0, 2 * panel.damping_ratio * w, w * w]
    zd, pd, kd = scipy.signal.bilinear_zpk(*scipy.signal.tf2zpk(b, a),
                                           fs=w / (2 * np.tan(w / (2 * fast_rate_hz))))
    sos = scipy.signal.zpk2sos(zd, pd, kd)
    return scipy.signal.sosfilt(sos, values)


def fractional_delay(values: np.ndarray, delay_s: float, fast_rate_hz: float) -> np.ndarray:
    """Delay ``values[channel, sample]`` (at rest, 0, at both ends) by ``delay_s`` [s]:
    a linear phase ``exp(-i omega delay)`` on the zero-padded spectrum."""
    x = np.atleast_2d(values)
    if delay_s == 0:
        return np.array(x, dtype=float)
    n = x.shape[1]
    size = scipy.fft.next_fast_len(2 * n)
    spectrum = np.fft.rfft(x, size, axis=1)
    omega = 2 * np.pi * np.fft.rfftfreq(size, 1.0 / fast_rate_hz)
    return np.fft.irfft(spectrum * np.exp(-1j * omega * delay_s), size, axis=1)[:, :n]
