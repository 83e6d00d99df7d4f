"""Fake installed plugin distributions for the plugin tests: a folder put on sys.path with a ``*.dist-info``."""

from __future__ import annotations

import textwrap
from pathlib import Path


def install_fake_plugin(site: Path, dist: str, module: str, source: str, version: str = "0.1") -> None:
    """Make ``site`` hold a distribution ``dist`` whose ``limmt`` entry point is the module ``module``."""
    site.mkdir(parents=True, exist_ok=True)
    (site / f"{module}.py").write_text(textwrap.dedent(source))
    info = site / f"{dist.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n")
    (info / "entry_points.txt").write_text(f"[limmt]\n{module} = {module}\n")


GOOD = """
    import limmt
    from pydantic import BaseModel, ConfigDict

    class ToyScorer:
        '''Scores every clip 100.'''
        name = "toy"

        class Config(BaseModel):
            model_config = ConfigDict(extra="forbid")
            threshold: float = 90

    @limmt.hookimpl
    def register_scorers(register):
        register(ToyScorer)

    @limmt.hookimpl
    def register_commands(cli):
        @cli.command()
        def toy():
            '''A command from a plugin.'''
            print("toy command ran")
"""

BROKEN_IMPORT = """
    import a_module_that_is_not_installed
"""

BROKEN_REGISTER = """
    import limmt

    @limmt.hookimpl
    def register_samplers(register):
        raise RuntimeError("sampler table missing")
"""

UNKNOWN_HOOK = """
    import limmt

    @limmt.hookimpl
    def register_flavours(register):
        pass
"""
