"""A stand-in ``process_test`` for the pipeline tests, until the lead's stages land.

Its "logs" are small JSON files ``{"support_scale": s, "seed": k, "work": n}``: a seeded,
7-mode modal system whose support stiffness is scaled by ``s``. It fills every part of the
results document and arrays, so the run, report, cache and campaign code is exercised
end to end. A log that is not such JSON raises :class:`LogFormatError` naming the file.
``work`` adds ``n`` eigenvalue solves of a 120x120 matrix (CPU time for the benchmark).
"""

from __future__ import annotations

import datetime
import hashlib
import json
from pathlib import Path

import numpy as np

from hopperid.errors import LogFormatError
from hopperid.pipeline.results import TestResult

COORDS = ("x1", "y1", "z1", "theta_x1", "theta_y1", "theta_z1", "x2")
BASE_HZ = np.array([6.1, 9.4, 12.3, 16.8, 21.0, 27.5, 34.9])
INITIAL = {"support.c_x": 2.0e4, "support.c_y": 2.0e4, "support.c_z": 3.0e4, "rod.c": 1.5e2}
CHANNELS = ("top.x", "top.y", "top.z")


def read_fake_log(path: Path) -> dict:
    """The JSON of one fake log; LogFormatError naming the file when it is not one."""
    try:
        raw = json.loads(Path(path).read_text(encoding="utf-8"))
        return {"support_scale": float(raw["support_scale"]), "seed": int(raw["seed"]),
                "work": int(raw.get("work", 0))}
    except (ValueError, KeyError, TypeError, UnicodeDecodeError) as exc:
        raise LogFormatError(f"{path}: not a readable log: {exc}") from None


def write_fake_log(path: Path, support_scale: float = 1.0, seed: int = 0, work: int = 0) -> Path:
    """Write one fake log."""
    path.write_text(json.dumps({"support_scale": support_scale, "seed": seed, "work": work}))
    return path


def _seed(logs: list[Path]) -> int:
    digest = hashlib.sha256(b"".join(Path(p).read_bytes() for p in logs)).digest()
    return int.from_bytes(digest[:8], "little")


def _frf(f_hz: np.ndarray, modes_hz: np.ndarray, zeta: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    w, wr = 2 * np.pi * f_hz, 2 * np.pi * modes_hz
    den = wr[:, None] ** 2 - w[None, :] ** 2 + 2j * zeta[:, None] * wr[:, None] * w[None, :]
    return np.einsum("cr,r,rf->cf", shapes[:3], shapes[6], 1 / den)[:, None, :]


def _margins(freqs: np.ndarray, operating: float, required: float) -> list[dict]:
    out = []
    for f in freqs:
        ratio = abs(f - operating) / operating
        out.append({"frequency_hz": f, "damping_ratio": 0.02, "margin_hz": abs(f - operating),
                    "margin_ratio": ratio, "side": "above" if f > operating else "below",
                    "clear": bool(ratio >= required),
                    "statement": f"{f:.2f} Hz is {100 * ratio:.0f} % from {operating:.3f} Hz"})
    return out


def process_test(settings, logs: list[Path]) -> TestResult:
    """The stand-in: a seeded modal system, identified with noise, 'updated'."""
    raws = [read_fake_log(p) for p in logs]
    rng = np.random.default_rng(_seed(logs))
    scale = raws[0]["support_scale"] * (1 + 0.002 * rng.standard_normal())
    for _ in range(sum(r["work"] for r in raws)):
        np.linalg.eigvals(rng.standard_normal((120, 120)))
    before = BASE_HZ.copy()
    after = BASE_HZ * np.r_[np.full(6, np.sqrt(scale)), 1.0]
    zeta = np.full(7, 0.02)
    shapes = np.linalg.qr(np.random.default_rng(7).standard_normal((7, 7)))[0]
    f = np.linspace(*settings.frf.band_hz, 300)
    h_true = _frf(f, after, zeta, shapes)
    h = h_true * (1 + 0.02 * rng.standard_normal(h_true.shape))
    ident = after * (1 + 0.002 * rng.standard_normal(7))
    modes = [{"frequency_hz": ident[r], "damping_ratio": zeta[r] * (1 + 0.05 * rng.standard_normal()),
              "frequency_std_hz": 0.01, "damping_ratio_std": 0.001, "mpc": 0.98, "mac": 0.95,
              "model_mode": r + 1,
              "shape": dict(zip(COORDS, shapes[:, r] + 0.05 * rng.standard_normal(7)))}
             for r in range(6)]
    orders = np.repeat(np.arange(2, 22, 2), 7)
    poles = np.tile(after, 10) * (1 + 0.01 * rng.standard_normal(70))
    params = {k: {"value": v * (scale if k.startswith("support") else 1.0),
                  "std": 0.01 * v, "initial": v} for k, v in INITIAL.items()}
    operating = settings.margins.band_hz[0]
    margins = _margins(after, operating, settings.margins.required_ratio)
    document = {
        "pipeline": {"name": settings.pipeline.name, "file": str(settings.path),
                     "hopperid_version": "0.1.0",
                     "created_utc": datetime.datetime.now(datetime.UTC).isoformat()},
        "inputs": {"logs": [{"path": str(p), "sha256": hashlib.sha256(Path(p).read_bytes()).hexdigest(),
                             "streams": [{"topic": "/imu/top", "samples": 1000, "sample_rate_hz": 500.0,
                                          "gaps": 0, "clipped": 0, "nonfinite": 0}]} for p in logs],
                   "setup": str(settings.pipeline.setup), "model": "model.toml"},
        "frfs": [{"key": "sweep", "log": str(logs[0]), "inputs": ["magnet"],
                  "channels": list(CHANNELS), "estimator": "H1"}],
        "modes": modes,
        "not_observed": [{"model_mode": 7, "frequency_hz": after[6], "reason": "above the band"}],
        "update": {"parameters": params, "identifiability": {"condition_number": 12.0},
                   "frf_error_db": {"before": {"sweep": 3.1, "all": 3.1}, "after": {"sweep": 0.4, "all": 0.4}},
                   "iterations": [{"iteration": 0, "cost": 1.0, "parameters": {}}]},
        "model_modes": {"before": [{"frequency_hz": x, "damping_ratio": 0.02} for x in before],
                        "after": [{"frequency_hz": x, "damping_ratio": 0.02,
                                   "shape": dict(zip(COORDS, shapes[:, r]))} for r, x in enumerate(after)]},
        "margins": margins,
        "verdict": "clear" if all(m["clear"] for m in margins) else "resonance risk",
        "warnings": ["stand-in process_test"],
    }
    arrays = {"frf.sweep.frequency_hz": f, "frf.sweep.H": h, "frf.sweep.coherence": np.full(h.shape, 0.99),
              "frf.sweep.model_initial": _frf(f, before, zeta, shapes), "frf.sweep.model_updated": h_true,
              "stabilization.order": orders.astype(float), "stabilization.frequency_hz": poles,
              "stabilization.damping_ratio": np.full(70, 0.02),
              "stabilization.stable": rng.random(70) > 0.3}
    return TestResult(document=document, arrays=arrays, updated_model_toml=f"# updated\nscale = {scale}\n",
                      review_inputs={"scale": scale}, warnings=("stand-in process_test",))
