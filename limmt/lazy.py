"""Names of a package imported on first use: a module's ``__getattr__`` and ``__dir__`` over a map of name to
defining module, so that importing the package stays cheap (no Zarr, MuJoCo or torch until a name is used)."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_names(package: str, exports: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for the module ``package`` exporting ``exports`` (name to the module that defines
    it); an unknown name raises an ``AttributeError`` that lists the exported ones."""
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}; it exports: "
                                 f"{', '.join(sorted(exports))}")
        value = getattr(importlib.import_module(exports[name]), name)
        namespace[name] = value  # looked up once
        return value

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__
