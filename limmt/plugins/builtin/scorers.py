"""The built-in scorer: ``physics`` (paper §3.1), registered as a plugin's would be."""

from __future__ import annotations

import limmt
from limmt.plugins.hookspecs import Register
from limmt.stages.score.physics import PhysicsScorer


@limmt.hookimpl
def register_scorers(register: Register) -> None:
    register(PhysicsScorer)
