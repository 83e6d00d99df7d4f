"""limmt: curate humanoid motion data for whole-body motion tracking (the LIMMT / GQS pipeline).

``__version__`` and ``hookimpl`` are made on first use: importing ``importlib.metadata`` and pluggy costs some 40 ms
that every start of the ``limmt`` command would spend before ``limmt.__main__`` can catch Ctrl-C.
"""

from __future__ import annotations

TYPE_CHECKING = False  # typing.TYPE_CHECKING, which type checkers read by name, without importing typing (9 ms)
if TYPE_CHECKING:
    from typing import Any

    import pluggy

    __version__: str
    hookimpl: pluggy.HookimplMarker

__plugin_api__ = "1"
"""The version of the hook interface in ``limmt.plugins.hookspecs``; bumped on any incompatible change."""


def __getattr__(name: str) -> Any:
    """``__version__`` (the installed distribution's; ``0.0.0+unknown`` in a source tree that was never installed)
    and ``hookimpl``, the decorator for plugin hook implementations: ``@limmt.hookimpl def register_formats(...)``."""
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            value: Any = version("limmt")
        except PackageNotFoundError:
            value = "0.0.0+unknown"
    elif name == "hookimpl":
        import pluggy

        value = pluggy.HookimplMarker("limmt")
    else:
        raise AttributeError(f"module 'limmt' has no attribute {name!r}")
    globals()[name] = value  # made once
    return value


__all__ = ("__plugin_api__", "__version__", "hookimpl")
