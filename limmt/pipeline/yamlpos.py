"""YAML with positions: the plain data of a document plus the line and column of every key and value in it.

Error messages about a spec must point into the file, and PyYAML's constructed objects have lost their marks, so
this module builds the data itself from PyYAML's composed node tree and keeps a mark per path on the way.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import Any

import yaml

Loc = tuple[Any, ...]
"""Where a value sits in the document: mapping keys and list indices from the top, ``()`` for the top itself."""

Problem = tuple[int, int, str]
"""``(line, column, message)``, 1-based."""

MAX_VALUES = 100_000
"""The most values a document may expand to. A spec has hundreds; aliases of aliases (a "billion laughs" file) expand
exponentially from a few hundred bytes, and are refused when they pass this, before they fill the memory."""


class _TooLarge(Exception):
    def __init__(self, node: yaml.Node) -> None:
        self.node = node


@dataclass
class Document:
    """A parsed YAML document.

    Attributes:
        data: the document as plain Python values (``None`` for an empty document or a syntax error).
        keys: ``(line, column)`` of each path's key; a list item's is that of the item itself.
        values: ``(line, column)`` of each path's value.
        problems: syntax errors and duplicate keys, each at its position.
    """

    data: Any = None
    keys: dict[Loc, tuple[int, int]] = field(default_factory=dict)
    values: dict[Loc, tuple[int, int]] = field(default_factory=dict)
    problems: list[Problem] = field(default_factory=list)


def _mark(mark: yaml.Mark) -> tuple[int, int]:
    return mark.line + 1, mark.column + 1


def parse(text: str) -> Document:
    """Parse one YAML document (safe tags only), recording positions and collecting duplicate keys.

    A syntax error gives a document with no data and a single problem at the parser's mark, as does a document that
    expands to more than :data:`MAX_VALUES` values (at the node being expanded when it did).
    """
    doc = Document()
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
        if root is not None:
            doc.keys[()] = doc.values[()] = _mark(root.start_mark)
            doc.data = _build(loader, root, (), doc, [MAX_VALUES])
    except _TooLarge as error:
        return Document(problems=[(*_mark(error.node.start_mark), f"the document expands to more than "
                                                                  f"{MAX_VALUES:,} values (aliases of aliases?); "
                                                                  f"refused")])
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        line, col = _mark(mark) if mark else (1, 1)
        message = " ".join(filter(None, (error.problem, error.context and f"({error.context})"))) or str(error)
        return Document(problems=[(line, col, message)])
    finally:
        loader.dispose()
    return doc


_PLAIN = {yaml.MappingNode: "tag:yaml.org,2002:map", yaml.SequenceNode: "tag:yaml.org,2002:seq"}


def _build(loader: yaml.SafeLoader, node: yaml.Node, path: Loc, doc: Document, budget: list[int]) -> Any:
    # Collections are built here, not by PyYAML's constructor, so their tags would pass unchecked otherwise.
    budget[0] -= 1
    if budget[0] < 0:
        raise _TooLarge(node)
    if type(node) in _PLAIN and node.tag != _PLAIN[type(node)]:
        doc.problems.append((*_mark(node.start_mark), f"unsupported tag {node.tag!r}"))
    if isinstance(node, yaml.MappingNode):
        own = {id(k) for k, _ in node.value if k.tag != "tag:yaml.org,2002:merge"}
        loader.flatten_mapping(node)  # `<<: *defaults` puts the anchored entries ahead of the mapping's own
        result: dict[Any, Any] = {}
        own_keys: set[Any] = set()
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            where = _mark(key_node.start_mark)
            if not isinstance(key, Hashable):
                doc.problems.append((*where, "a key must be a plain value, not a list or mapping"))
            elif key in own_keys:
                doc.problems.append((*where, f"duplicate key {key!r}"))
            else:
                # A later entry overrides a merged one silently, as YAML's merge keys mean it to.
                if id(key_node) in own:
                    own_keys.add(key)
                doc.keys[path + (key,)] = where
                doc.values[path + (key,)] = _mark(value_node.start_mark)
                result[key] = _build(loader, value_node, path + (key,), doc, budget)
        return result
    if isinstance(node, yaml.SequenceNode):
        items = []
        for index, item in enumerate(node.value):
            doc.keys[path + (index,)] = doc.values[path + (index,)] = _mark(item.start_mark)
            items.append(_build(loader, item, path + (index,), doc, budget))
        return items
    return loader.construct_object(node, deep=True)
