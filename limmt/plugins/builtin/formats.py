"""The built-in motion-file formats."""

from __future__ import annotations

import limmt
from limmt.formats.beyondmimic_npz import BeyondMimicNpz
from limmt.formats.gmr_pkl import GmrPkl
from limmt.formats.human_formats import AmassNpz, Lafan1Bvh, PhumaSmplxNpy
from limmt.formats.phuma_npy import PhumaNpy
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.plugins.hookspecs import Register


@limmt.hookimpl
def register_formats(register: Register) -> None:
    for fmt in (UnitreeCsv(), BeyondMimicNpz(), PhumaNpy(), GmrPkl(), AmassNpz(), Lafan1Bvh(), PhumaSmplxNpy()):
        register(fmt)
