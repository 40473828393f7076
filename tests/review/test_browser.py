"""Open the review in the rerun web viewer (headless Debian chromium) and look at it."""

from __future__ import annotations

import os

import numpy as np
import pytest

from hopperid.review import write_review
from tests.review.browser import missing, screenshot
from tests.review.synthetic import review

pytestmark = pytest.mark.browser

WAIT_MS = int(os.environ.get("HOPPERID_BROWSER_WAIT_MS", "8000"))
TIMEOUT_S = float(os.environ.get("HOPPERID_BROWSER_TIMEOUT_S", "60"))


def mac_yellow(rgb: np.ndarray) -> int:
    """Pixels of the MAC's diagonal (viridis yellow, MAC ~ 1): the welcome page has none."""
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    return int(np.sum((r > 220) & (g > 200) & (b < 90)))


@pytest.mark.skipif(bool(missing()), reason=missing() or "browser available")
def test_review_opens_in_the_web_viewer(tmp_path):
    from PIL import Image

    rrd = write_review(review(seed=4, iterations=3), tmp_path / "review.rrd")
    def drawn(png):
        return mac_yellow(np.asarray(Image.open(png).convert("RGB"))) > 2000

    png = screenshot(rrd, tmp_path / "review.png", wait_ms=WAIT_MS, until=drawn, timeout_s=TIMEOUT_S)
    rgb = np.asarray(Image.open(png).convert("RGB"))
    colours = np.unique(rgb.reshape(-1, 3), axis=0).shape[0]
    assert rgb.std() > 8 and colours > 100, f"blank page: std {rgb.std():.1f}, {colours} colours ({png})"
    assert mac_yellow(rgb) > 2000, f"the overview's MAC matrix is not drawn: recording not opened? ({png})"
