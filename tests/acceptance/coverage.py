"""Coverage of the update's standard deviations against the truth, over many virtual rigs.

Each rig draws its true shared parameters uniformly within +-8 % of
:data:`tests.acceptance.rig_logs.TRUE` (seeded), and is tested as a new user would:
200 Hz, a 60 s magnet sweep and a 60 s hammer test, the 8 shared parameters free.
A *faulty* rig adds the ordinary lab faults (:func:`hopperid.rig.sensors.random_lab_faults`:
3 mm mounting offsets per axis, 1.5 % sensitivity errors, 0-0.25 ms DAQ delays) and a
panel resonance under one hopper sensor axis inside the band.

Simulated logs are cached on disk (:func:`cache_folder`) under a key of the rig's source
code and the rig's spec, so reruns only update.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hopperid.ingest import load_setup
from hopperid.model import get_parameter, read_model, set_parameters
from hopperid.experiment.update import update_from_logs
from hopperid.rig.sensors import LabFaults, PanelResonance, random_lab_faults
from hopperid.rig.simulate import RigOptions
from hopperid.rig.truth import read_truth
from tests.acceptance.rig_logs import MODEL_FILE, SHARED, TRUE, LogSpec, setup_text, \
    simulate_log

ROOT = Path(__file__).resolve().parents[2]
#: Relative spread of the true parameters around TRUE.
SPREAD = 0.08
HOPPER_CHANNELS = tuple(f"s{k}.{a}" for k in range(1, 6) for a in "xyz")


#: The bundled model with a 5 kg fertilizer load (a ``fill`` body, inertia per kg).
LOADED_MODEL_FILE = MODEL_FILE.with_name("scaled_hopper_loaded.toml")
#: Table 1's rod mass [kg].
ROD_MASS_KG = 0.1068


@dataclass(frozen=True)
class Rig:
    """One virtual rig: its seed, true parameters, faults and the form of its truth.

    ``truth_model`` is the model file the rig simulates (the bundled one, or the loaded
    one: a fertilizer load the nominal model lacks) and ``form`` names the model-form error
    (``""``, ``"load"``, ``"rod"``); ``true`` holds its parameters (``fill.m``, ``rod.m``).
    """

    seed: int
    true: dict
    faults: LabFaults
    truth_model: Path = MODEL_FILE
    form: str = ""

    @property
    def name(self) -> str:
        kind = self.form or ('faulty' if self.faults.any else 'clean')
        panel = self.faults.panel
        return f"{kind}_{self.seed}" + (f"_{panel.frequency_hz:.0f}hz" if panel else "")


def model_form_rig(seed: int) -> Rig:
    """A rig with perfect sensors whose truth the nominal model cannot reach: even seeds
    carry a 3-10 kg load in the hopper (the loaded model's ``fill``), odd ones a rod 12 %
    heavier than Table 1's."""
    base = rig(seed)
    rng = np.random.default_rng([23, seed])
    if seed % 2 == 0:
        return Rig(seed, {**base.true, "fill.m": float(rng.uniform(3.0, 10.0))}, base.faults,
                   LOADED_MODEL_FILE, "load")
    return Rig(seed, {**base.true, "rod.m": 1.12 * ROD_MASS_KG}, base.faults, MODEL_FILE, "rod")


def rig(seed: int, faulty: bool = False, panel_hz: float | None = None) -> Rig:
    """The rig of ``seed``: true parameters within +-SPREAD, faults if ``faulty`` (the
    panel at ``panel_hz`` [Hz], or drawn in 25-43 Hz)."""
    rng = np.random.default_rng([11, seed])
    true = {k: float(v * (1 + rng.uniform(-SPREAD, SPREAD))) for k, v in TRUE.items()}
    faults = LabFaults()
    if faulty:
        drawn = float(rng.uniform(25.0, 43.0))
        panel = PanelResonance(str(rng.choice(HOPPER_CHANNELS)),
                               drawn if panel_hz is None else panel_hz, 0.02)
        setup = load_setup(_setup_path())
        faults = random_lab_faults({s.name: len(s.fields) for s in setup.sensors},
                                   seed=1000 + seed, panel=panel)
    return Rig(seed, true, faults)


def specs(r: Rig) -> dict[str, LogSpec]:
    """The rig's sweep and hammer tests (60 s at 200 Hz each)."""
    return {"sweep": LogSpec("chirp", 100 + 2 * r.seed, r.true, options=RigOptions(faults=r.faults)),
            "hammer": LogSpec("hammer", 101 + 2 * r.seed, r.true,
                              options=RigOptions(oversample=8, faults=r.faults))}


def _source_key() -> str:
    digest = hashlib.sha256()
    for path in sorted((ROOT / "hopperid" / "rig").glob("*.py")) + [
            MODEL_FILE, LOADED_MODEL_FILE, ROOT / "data" / "setup.toml"]:
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def cache_folder() -> Path:
    """``$HOPPERID_COVERAGE_CACHE`` or a folder in the temp dir, keyed by the rig source."""
    base = Path(os.environ.get("HOPPERID_COVERAGE_CACHE",
                               Path(tempfile.gettempdir()) / "hopperid-coverage"))
    folder = base / _source_key()
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _setup_path() -> Path:
    path = cache_folder() / "setup.toml"
    if not path.exists():
        path.write_text(setup_text(), encoding="utf-8")
    return path


def logs(r: Rig) -> list[Path]:
    """The rig's logs, simulated on first use (cached by spec)."""
    model, setup = read_model(r.truth_model), load_setup(_setup_path())
    out = []
    for name, spec in specs(r).items():
        key = hashlib.sha256(repr(spec).encode()).hexdigest()[:12]
        path = cache_folder() / f"{r.name}_{name}_{key}.mcap"
        if not path.exists() or not path.with_suffix(".truth.json").exists():
            tmp = path.with_name(path.stem + ".part.mcap")
            simulate_log(spec, model, setup, tmp)
            tmp.with_suffix(".truth.json").replace(path.with_suffix(".truth.json"))
            tmp.replace(path)
        out.append(path)
    return out


@dataclass(frozen=True)
class RigOutcome:
    """One rig's update against its truth."""

    rig: Rig
    result: object                 # UpdateResult
    relative_error: dict           # parameter -> estimate / true - 1
    z: dict                        # parameter -> (estimate - true) / std


def update_rig(r: Rig, free=SHARED, model_file: Path = MODEL_FILE, **options) -> RigOutcome:
    """``update_from_logs`` on the rig's two logs with ``model_file`` (the nominal model by
    default, whatever the rig's truth); errors against the truth."""
    model, setup = read_model(model_file), load_setup(_setup_path())
    paths = logs(r)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = update_from_logs(paths, setup, model, list(free), **options)
    true_model = set_parameters(read_model(r.truth_model), read_truth(paths[0]).true_parameters)
    rel, z = {}, {}
    for name in free:
        true = get_parameter(true_model, name)
        est = result.parameters[name]
        rel[name] = est.value / true - 1
        z[name] = (est.value - true) / est.std if est.std > 0 else np.inf
    return RigOutcome(r, result, rel, z)


def coverage(outcomes) -> dict:
    """Share of |z| <= 2, the median and the largest |z| over every (parameter, rig)."""
    z = np.abs([v for o in outcomes for v in o.z.values()])
    return {"within_2_std": float(np.mean(z <= 2)), "median_abs_z": float(np.median(z)),
            "max_abs_z": float(np.max(z)), "n": int(z.size)}
