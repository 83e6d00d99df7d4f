"""Where a spec's validation errors sit in its YAML: each pydantic error turned into (line, column, message), with
the valid keys listed for an unknown one."""

from __future__ import annotations

import difflib
from types import UnionType
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel

from limmt.pipeline import yamlpos

OWN = "spec"
"""Error type of the messages the spec writes itself; pydantic's own get the key prepended."""
OWN_AT_TYPE = "spec_type"
"""Same, but reported at the mapping's ``type:`` value rather than at the mapping."""


def locate(model: type[BaseModel], doc: yamlpos.Document, error: Any) -> yamlpos.Problem:
    """The position and message of one pydantic error."""
    loc = tuple(error["loc"]) + (("type",) if error["type"] == OWN_AT_TYPE else ())
    path: yamlpos.Loc = ()
    node, skipped, label = doc.data, False, ""
    for part in loc:
        # After a tagged value pydantic's loc has the tag, which is no key of the YAML; skip it once.
        if isinstance(node, dict) and not skipped and node.get("type") == part:
            skipped = True
            continue
        if path + (part,) not in doc.values:
            break  # a missing key: report it at the mapping that lacks it
        label += f"[{part}]" if isinstance(node, list) else f".{part}" if label else str(part)
        path, node, skipped = path + (part,), node[part], False
    at_key = error["type"] == "extra_forbidden" or isinstance(node, dict)
    line, col = (doc.keys if at_key else doc.values)[path]
    if error["type"] in (OWN, OWN_AT_TYPE):
        message = error["msg"]
    elif error["type"] == "missing":
        message = f"missing required key {loc[-1]!r}"
    elif error["type"] == "extra_forbidden":
        message = _unknown_key(loc[-1], _model_at(model, loc[:-1]))
    else:
        message = f"{label}: {error['msg']}" if label else error["msg"]
    return line, col, message


def _unknown_key(key: Any, model: type[BaseModel] | None) -> str:
    if model is None:
        return f"unknown key {key!r}"
    valid = [field.alias or name for name, field in model.model_fields.items()]
    close = difflib.get_close_matches(str(key), valid, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown key {key!r}{hint}; valid keys: {', '.join(valid)}"


def _unwrap(tp: Any) -> Any:
    """``tp`` without ``Annotated`` metadata and without ``None`` among its union members."""
    while True:
        if get_origin(tp) is Annotated:
            tp = get_args(tp)[0]
        elif get_origin(tp) in (Union, UnionType) and type(None) in get_args(tp):
            members = tuple(a for a in get_args(tp) if a is not type(None))
            tp = members[0] if len(members) == 1 else Union[members]  # noqa: UP007
        else:
            return tp


def _tag(tp: Any) -> Any:
    """The ``Literal`` value of a model's ``type`` field, if it has one."""
    field = getattr(tp, "model_fields", {}).get("type")
    values = get_args(field.annotation) if field is not None else ()
    return values[0] if values else None


def _model_at(tp: Any, loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The model that validates the value at pydantic's ``loc`` below ``tp``."""
    for part in loc:
        tp = _unwrap(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            field = tp.model_fields.get(part)
            tp = tp if field is None else field.annotation  # not a field: the tag of a one-member union
        elif get_origin(tp) in (Union, UnionType):  # a tagged union: the tag in `loc` picks the member
            tp = next((m for m in get_args(tp) if _tag(m) == part), None)
        else:
            args = get_args(tp)  # dict values or list items
            tp = args[-1] if args else None
    tp = _unwrap(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None
