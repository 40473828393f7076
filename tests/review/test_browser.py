"""Open the review in the rerun web viewer (headless Debian chromium) and look at every tab
as a person would: each view drawn on its default timeline, the force's drawn envelope
that of its data, the MAC values written, the camera still while a mode plays.

Slow (one viewer start per tab): marked ``slow`` and ``browser``. Screenshots go to
``HOPPERID_SCREENSHOT_DIR`` when set (to look at them), else to a temporary folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from hopperid.review import write_review
from hopperid.review.blueprint import Start, tab_names
from hopperid.review.frfs import COLOURS
from hopperid.review.geometry import BODY_COLOURS, GROUND_COLOUR
from hopperid.review.modal import STABLE
from hopperid.review.signals import AXIS_COLOURS
from tests.review.browser import missing, screenshot
from tests.review.synthetic import FORCE_N, review

pytestmark = [pytest.mark.browser, pytest.mark.slow,
              pytest.mark.skipif(bool(missing()), reason=missing() or "browser available")]

WAIT_MS = int(os.environ.get("HOPPERID_BROWSER_WAIT_MS", "6000"))
TIMEOUT_S = float(os.environ.get("HOPPERID_BROWSER_TIMEOUT_S", "300"))


def rgb(png: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(png).convert("RGB")).astype(int)


def near(image: np.ndarray, colour: tuple[int, ...], tol: int = 25) -> np.ndarray:
    """Mask of pixels within ``tol`` of ``colour`` in every channel."""
    return np.all(np.abs(image - np.array(colour[:3])) <= tol, axis=-1)


def mac_cells(image: np.ndarray) -> np.ndarray:
    """Pixels of MAC cells near 1 (dark blue)."""
    return near(image, (20, 60, 160), 30)


@pytest.fixture(scope="module")
def inputs():
    return review(seed=4, iterations=3)


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    out = Path(os.environ.get("HOPPERID_SCREENSHOT_DIR") or tmp_path_factory.mktemp("shots"))
    out.mkdir(parents=True, exist_ok=True)
    return out


def shoot(inputs, shots: Path, name: str, until, start: Start | None = None, **kw) -> Path:
    """Screenshot the tab ``name`` (opened by the blueprint) once ``until(image)`` holds."""
    start = start or Start(tab=tab_names(inputs).index(name.split("-")[0]))
    rrd = write_review(inputs, shots / f"{name}.rrd", start)
    png = screenshot(rrd, shots / f"{name}.png", wait_ms=WAIT_MS, until=lambda p: bool(until(rgb(p))),
                     timeout_s=TIMEOUT_S, interval_ms=2000, **kw)
    return png


def welcome(image: np.ndarray) -> bool:
    """rerun's welcome page (shown until the recording is): its blue "Welcome" source button."""
    box = image[66:84, 8:191]
    return int(((box[..., 2] > 180) & (box[..., 0] < 90)).sum()) > 1000


def test_overview_shows_the_modal_table_and_the_mac_values_as_text(inputs, shots):
    def drawn(image):
        left = image[100: image.shape[0] * 3 // 4, : image.shape[1] // 2]
        return image.mean() > 150 and not welcome(image) and np.all(left < 80, axis=-1).sum() > 4000

    image = rgb(shoot(inputs, shots, "Overview", drawn))
    assert drawn(image), "modal table and MAC values not drawn"
    assert mac_cells(image).sum() < 100, "the Overview draws no 2D view (it opens without compiling renderers)"


def test_modes_tab_ends_with_the_mac_cells_and_values(inputs, shots):
    start = Start(tab=tab_names(inputs).index("Modes"), inner=inputs.shapes[0].frequency_hz.size)

    def values(image) -> int:   # black value labels inside the cells' box
        rows, cols = np.nonzero(mac_cells(image))
        return int(np.all(image[rows.min():rows.max(), cols.min():cols.max()] < 80, axis=-1).sum()) if rows.size else 0

    want = 25 * inputs.modal.mac.size
    image = rgb(shoot(inputs, shots, "Modes-mac", lambda im: mac_cells(im).sum() > 3000 and values(im) > want, start))
    assert mac_cells(image).sum() > 3000, "the MAC is not drawn"
    assert values(image) > want, f"MAC values missing: {values(image)} text pixels"


def test_frf_tab_draws_measured_and_model_lines(inputs, shots):
    def drawn(image):
        return near(image, COLOURS["measured"]).sum() > 500 and near(image, COLOURS["model_updated"]).sum() > 500

    image = rgb(shoot(inputs, shots, "FRFs", drawn))
    for name in ("measured", "model_updated", "coherence"):
        assert near(image, COLOURS[name]).sum() > 300, f"no {name} line on the FRF tab"


def test_stabilization_tab_draws_poles(inputs, shots):
    image = rgb(shoot(inputs, shots, "Stabilization", lambda im: near(im, STABLE).sum() > 300))
    assert near(image, STABLE).sum() > 300, "no stable poles drawn"


def test_update_tab_draws_cost_and_parameters(inputs, shots):
    image = rgb(shoot(inputs, shots, "Update", lambda im: near(im, (200, 40, 40)).sum() > 200))
    assert near(image, (200, 40, 40)).sum() > 200, "no cost line"
    assert near(image, COLOURS["measured"]).sum() > 200, "no converging FRF"


def window_spans(mask: np.ndarray, width: int = 40) -> np.ndarray:
    """Drawn envelope height [px] per window of ``width`` image columns with line pixels."""
    cols = np.flatnonzero(mask.any(axis=0))
    spans = []
    for start in range(cols.min(), cols.max() - width, width):
        rows = np.flatnonzero(mask[:, start:start + width].any(axis=1))
        spans.append(rows.max() - rows.min() if rows.size else 0)
    return np.array(spans)


def test_force_trace_envelope_is_the_datas(inputs, shots):
    """The constant-amplitude chirp's strip chart (the log's second, right of the first) is
    drawn as tall at the end as at the start: min/max envelopes, nothing averaged away."""
    force = [k for k, t in enumerate(inputs.streams) if t.topic == "/rig/force"][0]
    assert force == 1 and len({t.log for t in inputs.streams}) == 1      # the right-hand strip chart
    start = Start(tab=tab_names(inputs).index("Signals"), inner=0)
    red = AXIS_COLOURS["x"]

    def right(image):
        mask = near(image, red)
        mask[:, : image.shape[1] // 2] = False                   # the accelerometer's chart
        mask[:, -200:] = False                                   # the legend
        return mask

    def settled(image):   # drawn (while loading the viewer may draw it smaller)
        mask = right(image)
        return mask.sum() > 2000 and np.median(window_spans(mask, 20)) > 40

    image = rgb(shoot(inputs, shots, "Signals-force", settled, start))
    spans = window_spans(right(image), 20)
    early, late = np.median(spans[: spans.size // 4]), np.median(spans[-spans.size // 4:])
    data = inputs.streams[force].values[0]
    quarter = data.size // 4
    want = np.ptp(data[-quarter:]) / np.ptp(data[:quarter])          # the data's late/early envelope: 1
    assert want == pytest.approx(1.0, abs=0.01) and np.ptp(data) == pytest.approx(2 * FORCE_N, rel=0.01)
    assert late / early == pytest.approx(want, abs=0.1), f"drawn envelope {early:.0f} px early, {late:.0f} px late"
    assert early > 40, f"force drawn {early:.0f} px tall: flattened?"


def test_signals_draw_distinct_axis_colours(inputs, shots):
    start = Start(tab=tab_names(inputs).index("Signals"), inner=0)
    def drawn(image):   # all three: the welcome page has a blue button
        return all(near(image, colour).sum() > 300 for colour in AXIS_COLOURS.values())

    image = rgb(shoot(inputs, shots, "Signals-imu", drawn, start))
    for axis, colour in AXIS_COLOURS.items():
        assert near(image, colour).sum() > 300, f"no {axis} line"


def test_camera_is_fixed_across_animation_frames(inputs, shots):
    k = tab_names(inputs).index("Modes")
    start = Start(tab=k, inner=inputs.shapes[0].frequency_hz.size - 1, timeline="mode_phase", playing=True)
    rrd = write_review(inputs, shots / "Modes.rrd", start)
    count = int(os.environ.get("HOPPERID_BROWSER_FRAMES", "24"))
    screenshot(rrd, shots / "Modes.png", wait_ms=WAIT_MS, count=count, interval_ms=3000, timeout_s=TIMEOUT_S * 2)
    body = BODY_COLOURS[1]       # the rod, which moves most in the last mode

    def drawn(image):
        return near(image, GROUND_COLOUR, 10).sum() > 20 and near(image, body, 30).sum() > 100

    frames = [rgb(f) for f in (shots / f"Modes-{i}.png" for i in range(count)) if f.exists()]
    frames = [f for f in frames if drawn(f)]
    assert len(frames) >= 4, f"the mode view was drawn in {len(frames)} of {count} screenshots"
    frames = frames[len(frames) // 2:]     # once loaded (the time panel appears and resizes the view)
    first, later = frames[0], frames[-1]
    ground_a, ground_b = near(first, GROUND_COLOUR, 10), near(later, GROUND_COLOUR, 10)
    overlap = (ground_a & ground_b).sum() / max((ground_a | ground_b).sum(), 1)
    assert overlap > 0.9, f"the ground points moved between frames (overlap {overlap:.2f}): the camera refits"
    moved = max((near(first, body, 30) ^ near(f, body, 30)).sum() for f in frames[1:])
    assert moved > 50, f"the rod did not move between frames ({moved} px): not playing?"


def test_mode_view_is_whole_on_the_time_timeline(inputs, shots):
    """Paused on ``time`` (the default), a mode view still draws every body and the ghost."""
    start = Start(tab=tab_names(inputs).index("Modes"), inner=inputs.shapes[0].frequency_hz.size - 1)

    def drawn(image):
        return near(image, GROUND_COLOUR, 10).sum() > 20 and near(image, BODY_COLOURS[1], 30).sum() > 100

    image = rgb(shoot(inputs, shots, "Modes-time", drawn, start))
    assert near(image, BODY_COLOURS[1], 30).sum() > 100, "the rod is not drawn on the time timeline"
    assert near(image, GROUND_COLOUR, 10).sum() > 20, "no ground points on the time timeline"
