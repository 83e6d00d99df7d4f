"""limmt's plugin system: pluggy hookspecs, the plugin manager, the component registry and the built-in plugins."""

from limmt.plugins.manager import get_plugin_manager, get_registry, set_plugin_manager
from limmt.plugins.registry import KINDS, Component, Registry

__all__ = ("KINDS", "Component", "Registry", "get_plugin_manager", "get_registry", "set_plugin_manager")
