from __future__ import annotations

import pytest

import limmt
from limmt.errors import PluginError
from limmt.plugins.manager import build_plugin_manager, get_plugin_manager, get_registry
from tests.plugin_helpers import BROKEN_IMPORT, BROKEN_REGISTER, GOOD, UNKNOWN_HOOK, install_fake_plugin


@pytest.fixture
def site(tmp_path, monkeypatch):
    site = tmp_path / "site"
    install_fake_plugin(site, "limmt-toy", "limmt_toy", GOOD, version="1.2")
    install_fake_plugin(site, "limmt-broken", "limmt_broken", BROKEN_IMPORT)
    install_fake_plugin(site, "limmt-badreg", "limmt_badreg", BROKEN_REGISTER)
    install_fake_plugin(site, "limmt-typo", "limmt_typo", UNKNOWN_HOOK)
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.delenv("LIMMT_LOAD_PLUGINS", raising=False)
    monkeypatch.delenv("LIMMT_STRICT_PLUGINS", raising=False)
    return site


def test_builtins_register_like_plugins():
    registry = build_plugin_manager(load_entrypoints=False).registry
    assert registry.names("formats") == ["unitree_csv", "beyondmimic_npz", "phuma_npy", "gmr_pkl", "amass_npz",
                                         "lafan1_bvh", "phuma_smplx_npy"]
    component = registry.get("formats", "unitree_csv")
    assert component.package == "limmt" and component.plugin == "limmt.plugins.builtin.formats"


def test_broken_plugins_are_reported_and_skipped(site, capsys):
    pm = build_plugin_manager()
    registry = pm.registry
    toy = registry.get("scorers", "toy")
    assert (toy.package, toy.version, toy.plugin) == ("limmt-toy", "1.2", "limmt_toy")
    assert toy.description == "Scores every clip 100."
    assert registry.names("formats")  # the built-ins still work
    assert {c.package for c in registry.components("samplers")} == {"limmt"}  # the broken one added none
    errors = capsys.readouterr().err
    assert "plugin 'limmt_broken' (limmt-broken 0.1) failed: ModuleNotFoundError" in errors
    assert "plugin 'limmt_badreg' (limmt-badreg 0.1) failed: RuntimeError: sampler table missing" in errors
    assert "plugin 'limmt_typo' (limmt-typo 0.1) failed" in errors and "register_flavours" in errors
    assert {f.plugin for f in pm.failures} == {"limmt_broken", "limmt_badreg", "limmt_typo"}


def test_strict_mode_raises(site, monkeypatch):
    monkeypatch.setenv("LIMMT_STRICT_PLUGINS", "1")
    with pytest.raises(PluginError, match="plugin .limmt_(broken|typo). .* failed"):
        build_plugin_manager()


def test_load_plugins_allow_list(site, monkeypatch, capsys):
    monkeypatch.setenv("LIMMT_LOAD_PLUGINS", "limmt-toy")
    assert build_plugin_manager().registry.names("scorers") == ["physics", "toy"]
    assert capsys.readouterr().err == ""
    monkeypatch.setenv("LIMMT_LOAD_PLUGINS", "")
    assert build_plugin_manager().registry.names("scorers") == ["physics"]  # the built-ins only


def test_a_name_taken_by_a_builtin_stays_with_it(capsys):
    class Clash:
        name = "unitree_csv"

    class Plugin:
        @limmt.hookimpl
        def register_formats(self, register):
            register(Clash())

    pm = build_plugin_manager(load_entrypoints=False)
    pm.register(Plugin(), name="clash")
    assert pm.registry.get("formats", "unitree_csv").plugin == "limmt.plugins.builtin.formats"
    assert "already registered by 'limmt.plugins.builtin.formats'" in capsys.readouterr().err


def test_the_testing_fixture_swaps_in_a_clean_manager(limmt_plugin_manager):
    assert get_plugin_manager() is limmt_plugin_manager
    assert get_registry().names("scorers") == ["physics"]

    class Scorer:
        name = "mine"

    class Plugin:
        @limmt.hookimpl
        def register_scorers(self, register):
            register(Scorer)

    limmt_plugin_manager.register(Plugin())
    assert get_registry().names("scorers") == ["physics", "mine"]  # the cached registry was rebuilt


def test_a_component_breaking_its_contract_is_reported_and_skipped(capsys):
    """A scorer must say which column is its ``keep``, and a sampler may use only inputs Stage III computes: one
    that does not is reported with its plugin and skipped, and the rest of the plugins stay."""
    from limmt.plugin_api import Sampler, Scorer

    class NoKeep(Scorer):
        name = "no-keep"
        roles = {"score": "scores/no-keep/value"}

        def columns(self):
            return {"scores/no-keep/value": float}

        def score(self, clip):
            return {"scores/no-keep/value": 0.0}

    class Unknown(Sampler):
        name = "unknown-inputs"
        uses = frozenset({"embedding", "mood"})

        def choose(self, candidates, count):
            return list(range(count))

    class Plugin:
        @limmt.hookimpl
        def register_scorers(self, register):
            register(NoKeep)

        @limmt.hookimpl
        def register_samplers(self, register):
            register(Unknown)

    pm = build_plugin_manager(load_entrypoints=False)
    pm.register(Plugin(), name="contract-breaker")
    registry = pm.registry
    assert not registry.has("scorers", "no-keep") and not registry.has("samplers", "unknown-inputs")
    assert registry.has("scorers", "physics") and registry.has("samplers", "wfps")
    errors = capsys.readouterr().err
    assert "scorer 'no-keep' declares no 'keep' column in its roles" in errors
    assert ("sampler 'unknown-inputs' uses unknown inputs ['mood']; the inputs are: embedding, complexity, "
            "score") in errors


def test_each_builtin_plugin_names_the_hooks_its_module_implements():
    """A built-in is registered before it is imported, by the one hook ``BUILTIN_PLUGINS`` names; a module that
    implemented another hook would have it silently never called."""
    import importlib

    from limmt.plugins.manager import BUILTIN_PLUGINS

    for module, hook in BUILTIN_PLUGINS.items():
        imported = importlib.import_module(module)
        hooks = {name for name in dir(imported) if hasattr(getattr(imported, name), "limmt_impl")}
        assert hooks == {hook}, module
