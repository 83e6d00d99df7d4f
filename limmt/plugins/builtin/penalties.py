"""The built-in physics penalty terms (paper §3.1), registered as a plugin's would be."""

from __future__ import annotations

import limmt
from limmt.plugins.hookspecs import Register
from limmt.stages.score.terms import BUILTIN_TERMS


@limmt.hookimpl
def register_penalties(register: Register) -> None:
    for term in BUILTIN_TERMS:
        register(term)
