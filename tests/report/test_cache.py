"""The report's figure cache: a figure is drawn again when, and only when, what draws it changed."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from limmt.report.cache import FigureCache, digest
from limmt.stages.select.sampler import SamplerConfig

drawn: list[object] = []


def draw(value: object) -> bytes:
    """A stand-in for a figure: records that it was drawn."""
    drawn.append(value)
    return f"png of {value}".encode()


def other(value: object) -> bytes:
    drawn.append(value)
    return b"another figure"


@dataclass(frozen=True)
class Inputs:
    values: np.ndarray
    label: str


def test_the_key_tells_apart_every_change_of_value_or_type():
    keys = [digest(1), digest(1.0), digest("1"), digest([1]), digest((1,)), digest(True), digest(None),
            digest(np.arange(3)), digest(np.arange(3.0)), digest(np.arange(3).reshape(3, 1)), digest({"a": 1}),
            digest({"b": 1}), digest(["a", "b"]), digest(["ab"]), digest(["a\0", "b"]), digest(["a", "\0b"]),
            digest(["int:1\0"]), digest(Inputs(np.zeros(2), "x")), digest(Inputs(np.zeros(2), "y")),
            digest(SamplerConfig(embedding="a")), digest(SamplerConfig(embedding="b"))]
    assert len(set(keys)) == len(keys)
    assert digest(Inputs(np.arange(4.0)[::2], "x")) == digest(Inputs(np.array([0.0, 2.0]), "x"))  # by value
    assert digest(np.array(["a", None], dtype=object)) == digest(["a", None])
    with pytest.raises(TypeError, match="cannot hash a set"):
        digest({1, 2})


def test_a_figure_is_read_back_until_its_inputs_change(tmp_path: Path):
    drawn.clear()
    folder = tmp_path / "report.figures"
    cache = FigureCache(folder)
    assert cache.png(draw, 1) == cache.png(draw, 1) == b"png of 1" and drawn == [1]
    assert FigureCache(folder).png(draw, 1) == b"png of 1" and drawn == [1]  # a later report reads it too
    assert FigureCache(folder).png(other, 1) == b"another figure" and drawn == [1, 1]  # another function, its own
    later = FigureCache(folder)
    assert later.png(draw, 2) == b"png of 2" and drawn == [1, 1, 2]
    later.prune()  # only what the latest report showed stays
    assert [path.read_bytes() for path in folder.iterdir()] == [b"png of 2"]
    unkept = FigureCache(None)
    unkept.png(draw, 2)
    unkept.png(draw, 2)
    assert drawn == [1, 1, 2, 2, 2]
