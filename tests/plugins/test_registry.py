from __future__ import annotations

import pytest

from limmt.errors import UnknownChoiceError
from limmt.plugins.registry import Component, Registry


def test_lookup_and_unknown_names_list_the_choices():
    registry = Registry([Component("samplers", "wfps", object(), "p", "pkg", "1"),
                         Component("samplers", "random", object(), "p", "pkg", "1")])
    assert registry.names("samplers") == ["wfps", "random"] and registry.has("samplers", "wfps")
    with pytest.raises(UnknownChoiceError, match="unknown sampler 'fps'; choose one of: random, wfps"):
        registry.get("samplers", "fps")
    with pytest.raises(UnknownChoiceError, match="unknown tracker 'x'; choose one of: \\(none registered\\)"):
        registry.get("trackers", "x")
