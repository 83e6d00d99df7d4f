"""``limmt plugins new``: a new plugin package, made from a template, one per kind of component.

The package is laid out as the examples under ``examples/`` are: ``pyproject.toml`` naming the module under the
``limmt`` entry-point group, the module (a minimal working component and its ``register_<kind>`` hook, importing only
``limmt.plugin_api``), ``tests/`` written with the fixtures of ``limmt.testing``, and a README. It installs as written
(``pip install -e DIR``), ``limmt plugins`` then lists the component, and its tests pass. The templates are package
data under ``limmt/plugins/templates/``, filled in with :class:`string.Template` (``$name``, ``$module``, ...).
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from string import Template

import limmt
from limmt.errors import LimmtError, UnknownChoiceError
from limmt.plugins.registry import KIND_SINGULAR


@dataclass(frozen=True)
class KindTemplate:
    """What ``plugins new`` makes for one kind of component.

    Attributes:
        kind: the registry kind it registers (``limmt.plugins.KINDS``).
        suffix: ends the class name (``knee_height`` -> ``KneeHeightTerm``), so a NAME never makes a keyword.
        summary: what the generated component does, a sentence for its docstring, README and pyproject.
    """

    kind: str
    suffix: str
    summary: str


TEMPLATES: dict[str, KindTemplate] = {
    "format": KindTemplate("formats", "Format", "The format reads and writes .npz archives of fps, joint_names and "
                                                "MuJoCo qpos rows."),
    "term": KindTemplate("penalties", "Term", "The term is how far the root body dips below min_height (m); its "
                                              "weight is 0, so S_phy is unchanged."),
    "scorer": KindTemplate("scorers", "Scorer", "The scorer keeps clips at least min_duration_s long; the score is "
                                                "the duration."),
    "embedder": KindTemplate("embedders", "Embedder", "The embedder gives a clip's duration and mean joint speed, "
                                                      "standardised over the training clips."),
    "sampler": KindTemplate("samplers", "Sampler", "The sampler chooses the first K candidates in store order (a "
                                                   "baseline)."),
    "tracker": KindTemplate("trackers", "Tracker", "The tracker holds each clip's first pose on the reference's root; "
                                                   "no learning (a baseline)."),
}
"""The kinds ``limmt plugins new`` takes, by the word on the command line."""

_NAME = re.compile(r"[a-z][a-z0-9]*(?:[-_][a-z0-9]+)*")


@dataclass(frozen=True)
class PluginNames:
    """The names a plugin package is made with, all from one NAME.

    Attributes:
        component: what a spec's ``type:`` (a penalty term: its key under ``score.terms``; a format: ``--format``)
            names it by, and the plugin's entry-point name: NAME as given.
        module: the Python module, ``limmt_`` and NAME with ``-`` as ``_``.
        distribution: the package ``pip`` installs, ``limmt-`` and NAME with ``_`` as ``-``.
    """

    component: str
    module: str
    distribution: str

    def class_name(self, suffix: str) -> str:
        """The component's class: NAME in CamelCase, then ``suffix``."""
        return "".join(part.capitalize() for part in re.split(r"[-_]", self.component)) + suffix


def plugin_names(name: str) -> PluginNames:
    """The names of a plugin called ``name``.

    Raises:
        LimmtError: ``name`` is not lower-case letters and digits, starting with a letter, in words joined by single
            ``-`` or ``_``.
    """
    if not _NAME.fullmatch(name):
        raise LimmtError(f"plugin name {name!r} is not allowed: use lower-case letters and digits, starting with a "
                         f"letter, words joined by single '-' or '_' (e.g. knee_height, first-k)")
    return PluginNames(name, "limmt_" + name.replace("-", "_"), "limmt-" + name.replace("_", "-"))


def render(kind: str, names: PluginNames) -> dict[str, str]:
    """The files of a ``kind`` plugin package called ``names``: path in the package to text.

    Raises:
        UnknownChoiceError: ``kind`` is not one of :data:`TEMPLATES`.
        LimmtError: the class NAME makes is a name the module imports (``motion`` makes ``MotionFormat``).
    """
    if kind not in TEMPLATES:
        raise UnknownChoiceError("plugin kind", kind, TEMPLATES)
    template = TEMPLATES[kind]
    fields = {"name": names.component, "module": names.module, "distribution": names.distribution,
              "cls": names.class_name(template.suffix), "kind": kind, "singular": KIND_SINGULAR[template.kind],
              "registry_kind": template.kind, "summary": template.summary,
              # A requirement cannot take a local version (0.0.0+unknown in a source tree never installed).
              "limmt_version": limmt.__version__.split("+", 1)[0]}
    folder = files("limmt.plugins") / "templates"
    texts = {
        "pyproject.toml": folder / "pyproject.toml.tmpl",
        "README.md": folder / "README.md.tmpl",
        f"{names.module}.py": folder / f"{kind}.py.tmpl",
        f"tests/test_{names.module}.py": folder / f"test_{kind}.py.tmpl",
    }
    rendered = {path: Template(source.read_text(encoding="utf-8")).substitute(fields)
                for path, source in texts.items()}
    imported = {alias.asname or alias.name for node in ast.walk(ast.parse(rendered[f"{names.module}.py"]))
                if isinstance(node, ast.ImportFrom | ast.Import) for alias in node.names}
    if fields["cls"] in imported:
        raise LimmtError(f"plugin name {names.component!r} makes the class {fields['cls']}, which the {kind} module "
                         f"imports from limmt.plugin_api; choose another name")
    return rendered


def write_plugin(kind: str, names: PluginNames, out: Path) -> list[Path]:
    """Write the ``kind`` plugin package called ``names`` into ``out`` (made if missing); returns the files written.

    Raises:
        LimmtError: ``out`` is a file or a folder that is not empty (nothing is overwritten), or as :func:`render`.
    """
    if out.exists() and not out.is_dir():
        raise LimmtError(f"{out} is a file; give --out a new or empty folder")
    if out.is_dir() and any(out.iterdir()):
        raise LimmtError(f"{out} is not empty; give --out a new or empty folder, so that no file is overwritten")
    rendered = render(kind, names)  # before anything is written: a refused name leaves no folder behind
    written = []
    for relative, text in rendered.items():
        path = out / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written
