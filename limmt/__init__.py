"""limmt: curate humanoid motion data for whole-body motion tracking (the LIMMT / GQS pipeline)."""

from importlib.metadata import PackageNotFoundError, version

import pluggy

try:
    __version__ = version("limmt")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__plugin_api__ = "1"
"""The version of the hook interface in ``limmt.plugins.hookspecs``; bumped on any incompatible change."""

hookimpl = pluggy.HookimplMarker("limmt")
"""Decorator for plugin hook implementations: ``@limmt.hookimpl def register_formats(register): ...``."""

__all__ = ("__plugin_api__", "__version__", "hookimpl")
