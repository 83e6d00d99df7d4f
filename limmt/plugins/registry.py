"""The registry: every component the loaded plugins registered, by kind and name, with the plugin that gave it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from limmt.errors import UnknownChoiceError

KINDS = ("formats", "penalties", "scorers", "embedders", "samplers", "trackers")
"""Component kinds, each with its ``register_<kind>`` hook."""

KIND_SINGULAR = {"formats": "format", "penalties": "penalty term", "scorers": "scorer", "embedders": "embedder",
                 "samplers": "sampler", "trackers": "tracker"}


@dataclass(frozen=True)
class Component:
    """A registered component.

    Attributes:
        kind: one of ``KINDS``.
        name: what a spec's ``type:`` or ``--format`` names it by.
        obj: the registered object or class.
        plugin: the name the plugin was registered under (an entry-point name, or the built-in module).
        package: the distribution that ships the plugin.
        version: that distribution's version.
    """

    kind: str
    name: str
    obj: Any
    plugin: str
    package: str
    version: str

    @property
    def description(self) -> str:
        text = getattr(self.obj, "description", "") or (getattr(self.obj, "__doc__", "") or "")
        return text.strip().splitlines()[0] if text.strip() else ""


class Registry:
    """Components by kind and name, in registration order (built-ins first)."""

    def __init__(self, components: list[Component]) -> None:
        self._by_kind: dict[str, dict[str, Component]] = {kind: {} for kind in KINDS}
        for component in components:
            self._by_kind[component.kind][component.name] = component

    def names(self, kind: str) -> list[str]:
        return list(self._by_kind[kind])

    def components(self, kind: str | None = None) -> list[Component]:
        kinds = KINDS if kind is None else (kind,)
        return [c for k in kinds for c in self._by_kind[k].values()]

    def objects(self, kind: str) -> list[Any]:
        """The registered objects of ``kind`` (format instances, scorer classes, ...), in registration order."""
        return [c.obj for c in self._by_kind[kind].values()]

    def get(self, kind: str, name: str) -> Component:
        """The component ``name`` of ``kind``; an unknown name raises an error that lists the registered ones."""
        try:
            return self._by_kind[kind][name]
        except KeyError:
            raise UnknownChoiceError(KIND_SINGULAR[kind], name, self.names(kind)) from None

    def has(self, kind: str, name: str) -> bool:
        return name in self._by_kind[kind]

    def build(self, kind: str, settings: Any, default: str, *args: Any) -> Any:
        """An instance of the component a spec block names, configured by it: ``settings`` is the validated block
        (a pydantic model whose ``type`` names the component), a plain mapping of the same shape, or None for
        ``default`` with its defaults. Both forms give the same configuration, so the same config hash, as the
        defaults spelled out. ``args`` go to the component after its config (e.g. the robot)."""
        data = settings.model_dump() if hasattr(settings, "model_dump") else dict(settings or {})
        component = self.get(kind, data.pop("type", default)).obj
        # The registry goes along as validation context, for configs that refer to other components (the physics
        # scorer's penalty terms).
        return component(component.Config.model_validate(data, context={"registry": self}), *args)
