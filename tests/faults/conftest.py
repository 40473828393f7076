"""Fault-suite settings: few hypothesis examples by default, many under ``-m slow``.

``FAST`` and ``THOROUGH`` are hypothesis settings profiles applied per test; the default
suite runs the fast ones, ``python -m pytest -m slow tests/faults`` the thorough ones.
``FEW`` and ``MANY`` are the same pair for properties whose every example is a whole
identification (1-2 s each): two examples by default, the slow-marked variant twenty.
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
FEW = settings(max_examples=2, deadline=None,
               suppress_health_check=[HealthCheck.function_scoped_fixture])
MANY = settings(max_examples=20, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
