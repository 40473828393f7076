"""A synthetic review built from the paper's model (seeded): model FRFs as the "measured"
ones with noise, model modes, a fake stabilization diagram, a fake update history."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hopperid.modal import mac
from hopperid.model import assemble, excitation_vector, frf, modal_analysis, point_outputs, read_model, \
    set_parameters, build_chain
from hopperid.review.build import model_geometry, shape_animation
from hopperid.review.inputs import FrfReview, ModalReview, ReviewInputs, StabilizationReview, StreamTrace, \
    UpdateHistory

MODEL_FILE = Path(__file__).resolve().parents[2] / "data" / "models" / "scaled_hopper.toml"
SENSORS = {"s1": (0.15, 0.25, 0.17), "s2": (-0.15, 0.25, 0.17), "s3": (0.15, -0.25, 0.17)}
PARAMETER = "support.c_z"
FORCE_N = 0.51
AXES = {"s1": ("x", "y", "z"), "s2": ("x", "y", "z"), "s3": ("z", "y", "-x")}


def streams(seed: int = 0, samples: int = 2000, rate_hz: float = 1000.0) -> tuple[StreamTrace, ...]:
    """Two streams: an accelerometer with a gap and clipping, and the excitation force."""
    rng = np.random.default_rng(seed)
    t = np.arange(samples) / rate_hz
    acc = np.vstack([np.sin(2 * np.pi * 8 * t), np.cos(2 * np.pi * 8 * t), 9.81 + rng.normal(0, 0.1, samples)])
    acc[0] = np.clip(acc[0], -0.9, 0.9)
    keep = np.ones(samples, bool)
    keep[500:520] = False
    imu = StreamTrace(log="test", topic="/rig/imu/s1", time_s=t[keep],
                      channels=tuple(f"linear_acceleration.{a}" for a in "xyz"), units=("m/s^2",) * 3,
                      values=acc[:, keep], gap_index=[500], gap_missing=[20],
                      clipped_index=(np.flatnonzero(np.abs(acc[0, keep]) >= 0.9), [], []))
    return imu, chirp_force()


def chirp_force(duration_s: float = 60.0, rate_hz: float = 2000.0, amplitude_n: float = FORCE_N) -> StreamTrace:
    """A constant-amplitude linear chirp 2 -> 45 Hz: many samples per screen pixel, so an
    averaging plot would draw it decaying."""
    t = np.arange(int(duration_s * rate_hz)) / rate_hz
    phase = 2 * np.pi * (2.0 * t + 0.5 * (43.0 / duration_s) * t ** 2)
    return StreamTrace(log="test", topic="/rig/force", time_s=t, channels=("wrench.force.x",), units=("N",),
                       values=amplitude_n * np.sin(phase)[None], gap_index=[], gap_missing=[], clipped_index=([],))


def review(seed: int = 0, iterations: int = 4) -> ReviewInputs:
    """The whole synthetic review."""
    rng = np.random.default_rng(seed)
    model = read_model(MODEL_FILE)
    chain = build_chain(model)
    f = np.linspace(1.0, 45.0, 300)
    outputs = np.vstack([point_outputs(chain, "hopper", p, ("x", "y", "z")) for p in SENSORS.values()])
    names = tuple(f"{s}.{a}" for s in SENSORS for a in "xyz")
    u = excitation_vector(model, chain, "magnet")
    k0 = 80e3
    history = [k0 * r for r in np.linspace(0.7, 1.0, iterations)]
    lms = [assemble(set_parameters(model, {PARAMETER: k})) for k in history]
    h_hist = np.array([frf(lm, f, u, outputs, kind="accelerance") for lm in lms])
    truth = h_hist[-1]
    measured = truth * (1 + 0.02 * rng.standard_normal(truth.shape))
    coherence = np.clip(0.97 + 0.02 * rng.standard_normal(truth.shape), 0, 1)
    modes = modal_analysis(lms[-1])
    fr = modes.frequency_hz
    orders = np.arange(2, 22, 2)
    stab = StabilizationReview(
        orders=orders, frequency_hz=tuple(np.sort(np.r_[fr[: min(o // 2, fr.size)], rng.uniform(1, 45, 2)]) for o in orders),
        damping_ratio=tuple(np.full(min(o // 2, fr.size) + 2, 0.02) for o in orders),
        stable=tuple(np.isin(np.sort(np.r_[fr[: min(o // 2, fr.size)], np.full(2, -1.0)]), fr)[::1] for o in orders),
        selected_hz=fr[:5])
    measured_shapes = modes.complex_shapes[:, :5] + 0.05 * rng.standard_normal((7, 5))
    mac_m = mac(measured_shapes, modes.shapes)
    modal = ModalReview(frequency_hz=fr[:5] * 1.01, damping_ratio=modes.damping_ratio[:5], frequency_std_hz=np.full(5, 0.01),
                        damping_std=np.full(5, np.nan), mpc=np.full(5, 0.98), model_mode=np.arange(5), mac=mac_m,
                        model_frequency_hz=fr, model_damping_ratio=modes.damping_ratio)
    geometry = model_geometry(model, tuple(SENSORS), np.array(list(SENSORS.values())),
                              sensor_axes=[AXES[s] for s in SENSORS], excitations=[("hammer", (0.1, 0.2, 0.3), ())])
    anims = (shape_animation(model, geometry, "model", fr, modes.shapes, modes.coordinates, frames=12,
                             damping_ratio=modes.damping_ratio),
             shape_animation(model, geometry, "measured", fr[:5] * 1.01, measured_shapes, modes.coordinates, frames=12,
                             damping_ratio=modes.damping_ratio[:5]))
    update = UpdateHistory(parameter_names=(PARAMETER,), parameters=np.array(history)[:, None],
                           cost=np.geomspace(1.0, 1e-3, iterations), model_frf=(h_hist,), parameter_units=("N/m",),
                           parameter_std=np.array([12.0]))
    frf_review = FrfReview(frequency_hz=f, measured=measured, coherence=coherence, outputs=names, inputs=("magnet",),
                           unit="m/(N s^2)", model_initial=h_hist[0], model_updated=h_hist[-1])
    return ReviewInputs(title="synthetic review", streams=streams(seed), frfs=(frf_review,), stabilization=stab,
                        modal=modal, geometry=geometry, shapes=anims, update=update, notes="Synthetic data.")
