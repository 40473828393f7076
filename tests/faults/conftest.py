"""Fault-suite settings: few hypothesis examples by default, many under ``-m slow``.

``FAST`` and ``THOROUGH`` are hypothesis settings profiles applied per test; the default
suite runs the fast ones, ``python -m pytest -m slow tests/faults`` the thorough ones.
"""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, settings

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "data"
FAST = settings(max_examples=5, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
THOROUGH = settings(max_examples=300, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
