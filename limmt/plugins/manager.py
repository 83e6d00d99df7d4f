"""The plugin manager: built-in plugins first, then every ``limmt`` entry point, each loaded on its own.

A plugin that fails to import, declares a hook limmt does not have, or raises while registering is reported on
stderr (plugin, package, version, error) and skipped; the rest keep working. Environment:

- ``LIMMT_LOAD_PLUGINS``: comma-separated entry-point or package names to load (an empty string loads none).
- ``LIMMT_STRICT_PLUGINS=1``: raise instead of skipping a broken plugin.
"""

from __future__ import annotations

import importlib
import os
import sys
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

import pluggy

import limmt
from limmt.errors import PluginError
from limmt.plugins import hookspecs
from limmt.plugins.registry import KIND_SINGULAR, KINDS, Component, Registry

ENTRY_POINT_GROUP = "limmt"

BUILTIN_PLUGINS = {"limmt.plugins.builtin.formats": "register_formats",
                   "limmt.plugins.builtin.penalties": "register_penalties",
                   "limmt.plugins.builtin.scorers": "register_scorers",
                   "limmt.plugins.builtin.embedders": "register_embedders",
                   "limmt.plugins.builtin.samplers": "register_samplers",
                   "limmt.plugins.builtin.command_tracker": "register_trackers",
                   "limmt.plugins.builtin.trackers": "register_trackers"}
"""Modules of the built-in plugins, each with the one hook it implements, registered as third-party plugins are but
imported when that hook is first called (see :class:`BuiltinPlugin`)."""


@dataclass(frozen=True)
class PluginFailure:
    """A plugin that was skipped, and why."""

    plugin: str
    package: str
    version: str
    error: str

    def __str__(self) -> str:
        return f"plugin {self.plugin!r} ({self.package} {self.version}) failed: {self.error}"


class BuiltinPlugin:
    """A built-in plugin module, imported when its hook is first called. The modules import their components'
    libraries (MuJoCo, zarr, numpy), and the command line asks the manager for the plugins' commands before it runs
    or lists any command: registered unimported, built-ins cost ``limmt --help`` nothing."""

    def __init__(self, module: str, hook: str) -> None:
        self.module = module

        def call(register: hookspecs.Register) -> None:
            getattr(importlib.import_module(module), hook)(register)

        call.__name__ = hook
        setattr(self, hook, limmt.hookimpl(call))

    def __repr__(self) -> str:
        return f"<built-in plugin {self.module}>"


class LimmtPluginManager(pluggy.PluginManager):
    """A pluggy manager that knows each plugin's package and builds the component registry."""

    def __init__(self) -> None:
        super().__init__("limmt")
        self.add_hookspecs(hookspecs)
        self.origins: dict[str, tuple[str, str]] = {}
        self.failures: list[PluginFailure] = []
        self._registry: Registry | None = None

    def register(self, plugin: Any, name: str | None = None, *, package: str = "", version: str = "") -> str | None:
        """Register a plugin object or module; ``package`` and ``version`` say where it comes from."""
        registered = super().register(plugin, name)
        if registered is not None:
            self.origins[registered] = (package or "(registered at runtime)", version)
            try:
                self.check_pending()
            except pluggy.PluginValidationError as error:
                super().unregister(name=registered)
                self.origins.pop(registered)
                raise PluginError(str(error)) from error
        self._registry = None
        return registered

    def unregister(self, plugin: Any = None, name: str | None = None) -> Any:
        removed = super().unregister(plugin, name)
        self._registry = None
        return removed

    def fail(self, plugin: str, package: str, version: str, error: BaseException) -> None:
        """Record and report a broken plugin, or raise under ``LIMMT_STRICT_PLUGINS=1``."""
        failure = PluginFailure(plugin, package, version, f"{type(error).__name__}: {error}")
        if os.environ.get("LIMMT_STRICT_PLUGINS") == "1":
            raise PluginError(str(failure)) from error
        self.failures.append(failure)
        print(f"limmt: {failure} (skipped; LIMMT_STRICT_PLUGINS=1 makes this fatal)", file=sys.stderr)

    @property
    def registry(self) -> Registry:
        """The components of every registered plugin (built once, rebuilt after a register or unregister)."""
        if self._registry is None:
            self._registry = Registry(self._collect())
        return self._registry

    def _collect(self) -> list[Component]:
        components: list[Component] = []
        taken: dict[tuple[str, str], Component] = {}
        for kind in KINDS:
            hook = getattr(self.hook, f"register_{kind}")
            # get_hookimpls() lists the oldest registration first, so built-ins keep their names when a plugin
            # reuses one.
            for impl in hook.get_hookimpls():
                package, version = self.origins.get(impl.plugin_name, ("(unknown)", ""))
                batch: list[Component] = []

                def register(obj: Any, _kind: str = kind, _impl: Any = impl, _batch: list = batch) -> None:
                    name = getattr(obj, "name", None)
                    if not isinstance(name, str) or not name:
                        raise PluginError(f"a {KIND_SINGULAR[_kind]} must have a non-empty string `name`, "
                                          f"got {obj!r}")
                    check = getattr(obj, "check_contract", None)  # a component's own rules, e.g. a scorer's roles
                    if callable(check):
                        check()
                    _batch.append(Component(_kind, name, obj, _impl.plugin_name, package, version))

                try:
                    impl.function(register=register)
                except Exception as error:  # a plugin's bug must not take the others down
                    self.fail(impl.plugin_name, package, version, error)
                    continue
                for component in batch:
                    key = (kind, component.name)
                    if key in taken:
                        owner = taken[key]
                        self.fail(component.plugin, package, version, PluginError(
                            f"{KIND_SINGULAR[kind]} {component.name!r} is already registered by {owner.plugin!r}"))
                        continue
                    taken[key] = component
                    components.append(component)
        return components


def _selected(names: set[str] | None, *candidates: str) -> bool:
    return names is None or any(c in names for c in candidates)


def build_plugin_manager(*, load_entrypoints: bool = True) -> LimmtPluginManager:
    """A manager with the built-in plugins and (unless told not to) the installed entry-point plugins."""
    pm = LimmtPluginManager()
    for module, hook in BUILTIN_PLUGINS.items():
        pm.register(BuiltinPlugin(module, hook), name=module, package="limmt", version=limmt.__version__)
    if not load_entrypoints:
        return pm
    allow = os.environ.get("LIMMT_LOAD_PLUGINS")
    names = None if allow is None else {n.strip() for n in allow.split(",") if n.strip()}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        package = ep.dist.name if ep.dist else "(unknown)"
        version = ep.dist.version if ep.dist else ""
        if not _selected(names, ep.name, package) or pm.has_plugin(ep.name):
            continue
        try:
            pm.register(ep.load(), name=ep.name, package=package, version=version)
        except Exception as error:  # an import error, a syntax error, a bad hook: report it and go on
            pm.fail(ep.name, package, version, error)
    return pm


_current: LimmtPluginManager | None = None


def get_plugin_manager() -> LimmtPluginManager:
    """The process-wide plugin manager, built on first use."""
    global _current
    if _current is None:
        _current = build_plugin_manager()
    return _current


def set_plugin_manager(pm: LimmtPluginManager | None) -> LimmtPluginManager | None:
    """Install ``pm`` as the process-wide manager (``None``: build afresh on next use); returns the previous one."""
    global _current
    previous, _current = _current, pm
    return previous


def get_registry() -> Registry:
    """The registry of the process-wide plugin manager."""
    return get_plugin_manager().registry
