"""The spec reference: every key of a spec and every option of each registered component, as Markdown, generated
from the same models that validate a spec (``limmt spec reference``; README's "Spec reference" is its output)."""

from __future__ import annotations

import json
import re
from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from limmt.pipeline.executor import DaskExecutorSpec, LocalExecutorSpec
from limmt.pipeline.spec import (
    STAGE_KINDS,
    CorpusSection,
    Export,
    FilesSource,
    ReportSection,
    RetargetSection,
    SegmentTransform,
    Spec,
    SyntheticSource,
    TrackSection,
)
from limmt.plugins import get_registry
from limmt.plugins.registry import KIND_SINGULAR, Registry

_PLUGIN_KINDS = {"score": "scorers", "embed": "embedders", "select": "samplers", "track": "trackers"}


def _type_name(field: FieldInfo) -> str:
    text = str(field.annotation).replace("<class '", "").replace("'>", "").replace("NoneType", "None")
    text = re.sub(r"\b(?:\w+\.)+(\w+)", r"\1", text)  # limmt.pipeline.spec.Export -> Export
    return text.replace("BaseModel", "mapping").replace("|", "\\|")  # a bare | would split the table cell


def _default(field: FieldInfo) -> str:
    if field.is_required():
        return "required"
    value = field.default_factory() if field.default_factory is not None else field.default
    if value is PydanticUndefined:
        return ""
    if isinstance(value, BaseModel):
        value = value.model_dump(mode="json")
    return json.dumps(value, default=str)


def _table(model: type[BaseModel], skip: tuple[str, ...] = ("type",)) -> list[str]:
    rows = ["| key | type | default | meaning |", "|---|---|---|---|"]
    for name, field in model.model_fields.items():
        if name in skip:
            continue
        description = " ".join((field.description or (field.title or "")).split()).replace("|", "\\|")
        rows.append(f"| `{name}` | `{_type_name(field)}` | `{_default(field)}` | {description} |")
    return rows if len(rows) > 2 else ["(no options)"]


def _doc(model: Any) -> str:
    return " ".join((model.__doc__ or "").split())


def spec_reference(registry: Registry | None = None) -> str:
    """The reference as Markdown, for the components ``registry`` provides (default: the process-wide one)."""
    registry = registry or get_registry()
    lines = ["Top-level keys, in the order the stages run:", ""]
    lines += _table(Spec, skip=())
    sections: list[tuple[str, Any]] = [
        ("corpus", CorpusSection), ("corpus.source: {type: files}", FilesSource),
        ("corpus.source: {type: synthetic}", SyntheticSource),
        ("executor: {type: local}", LocalExecutorSpec), ("executor: {type: dask}", DaskExecutorSpec),
        ("retarget", RetargetSection), ("transform: [{type: segment}]", SegmentTransform),
    ]
    for heading, model in sections:
        lines += ["", f"### `{heading}`", "", _doc(model), "", *_table(model, skip=("type",))]
    for key in STAGE_KINDS:
        kind = _PLUGIN_KINDS[key]
        components = registry.components(kind)
        where = "each selection under `select:`" if key == "select" else f"`{key}:`"
        lines += ["", f"### {where}: {KIND_SINGULAR[kind]} plugins", ""]
        if key == "track":
            lines += [_doc(TrackSection), "", *_table(TrackSection), "", "The tracker's own settings:", ""]
        if not components:
            lines.append(f"No {kind} are registered yet.")
        for component in components:
            config = getattr(component.obj, "Config", None)
            description = getattr(component.obj, "description", "") or _doc(component.obj)
            lines += ["", f"#### `type: {component.name}` ({component.plugin})", "", " ".join(description.split()),
                      ""]
            lines += _table(config) if isinstance(config, type) and issubclass(config, BaseModel) else [
                "(no options)"]
    lines += ["", "### each entry of `export:`", "", _doc(Export), "", *_table(Export, skip=("type",))]
    for component in registry.components("formats"):
        if component.obj.can_write:
            options = getattr(component.obj, "WriteOptions", None)
            lines += ["", f"#### `type: {component.name}`", "", component.obj.description, ""]
            lines += _table(options) if options is not None else ["(no options)"]
    lines += ["", "### `report`", "", _doc(ReportSection), "", *_table(ReportSection)]
    return "\n".join(lines) + "\n"
