"""Tests of limmt.pipeline.yamlpos: plain data plus the position of every key and value."""

from __future__ import annotations

from limmt.pipeline.yamlpos import parse

TEXT = """\
# a comment first
a:
  b: 1
  c: [x, {d: 2}]
e:
  - f: yes
"""


def test_data_is_what_safe_load_gives() -> None:
    assert parse(TEXT).data == {"a": {"b": 1, "c": ["x", {"d": 2}]}, "e": [{"f": True}]}


def test_positions_of_keys_and_values() -> None:
    doc = parse(TEXT)
    assert doc.keys[()] == doc.values[()] == (2, 1)
    assert doc.keys[("a",)] == (2, 1) and doc.values[("a",)] == (3, 3)
    assert doc.keys[("a", "b")] == (3, 3) and doc.values[("a", "b")] == (3, 6)
    assert doc.values[("a", "c", 0)] == (4, 7)
    assert doc.keys[("a", "c", 1, "d")] == (4, 11) and doc.values[("a", "c", 1, "d")] == (4, 14)
    assert doc.keys[("e", 0)] == (6, 5) and doc.values[("e", 0, "f")] == (6, 8)
    assert doc.problems == []


def test_duplicate_keys_keep_the_first_value() -> None:
    doc = parse("a: 1\nb: {x: 1, x: 2}\na: 3\n")
    assert doc.data == {"a": 1, "b": {"x": 1}}
    assert doc.problems == [(2, 11, "duplicate key 'x'"), (3, 1, "duplicate key 'a'")]


def test_syntax_error_gives_one_problem_and_no_data() -> None:
    doc = parse("a: [1, 2\nb: 3\n")
    assert doc.data is None
    assert len(doc.problems) == 1 and doc.problems[0][:2] == (2, 2)
    assert "while parsing a flow sequence" in doc.problems[0][2]


def test_unsafe_tags_are_refused_at_their_position() -> None:
    scalar = parse("a: 1\nb: !!python/object/apply:os.system echo\n")
    assert scalar.data is None
    assert scalar.problems[0][:2] == (2, 4)
    assert "could not determine a constructor" in scalar.problems[0][2]
    collection = parse("a: 1\nb: !!python/object/apply:os.system [echo]\n")
    assert collection.problems == [(2, 4, "unsupported tag 'tag:yaml.org,2002:python/object/apply:os.system'")]


def test_empty_document() -> None:
    doc = parse("")
    assert (doc.data, doc.problems) == (None, [])


def test_merge_keys_inline_the_anchor_and_own_keys_override() -> None:
    doc = parse("base: &b {x: 1, y: 2}\nuse:\n  <<: *b\n  y: 3\n  y: 4\n")
    assert doc.data == {"base": {"x": 1, "y": 2}, "use": {"x": 1, "y": 3}}
    assert doc.problems == [(5, 3, "duplicate key 'y'")]
    assert doc.keys[("use", "x")] == (1, 11) and doc.keys[("use", "y")] == (4, 3)
