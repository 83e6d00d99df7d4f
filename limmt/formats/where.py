"""``--where``: a small, safe condition language over a store's per-clip columns, evaluated with numpy.

An expression is a condition on each clip, e.g. ``source == "amass" and split == "train"``,
``scores/physics/s_phy >= 95 and not labels/flagged``, ``length > 300 or fps == 120``,
``labels/behaviour in ("walk", "turn")``, ``0.5 < height <= 2``, ``keep == false and s_phy < 95``. Names are
columns:

- the clip table's one-value columns, bare (``clip_id``, ``name``, ``source``, ``split``, ``file``, ``fps``,
  ``start``, ``length``, ``missing_joints``; a human store's ``height`` and ``gender``; a segment store's ``parent``
  and ``parent_start``; a mirror store's ``mirrored`` and ``parent``);
- derived (N,) columns by their path as written, slashes and all (``scores/physics/s_phy``);
- ``selections/<name>``: true for the clips of that selection;
- or any of these by a shorter ending, in whole parts, that no other column ends with (``s_phy``, ``physics/s_phy``;
  see :class:`ColumnNames`).

The grammar is Python's, cut down to: ``and``, ``or``, ``not``, comparisons (``== != < <= > >=``, chained as in
Python, and ``in`` / ``not in`` with a tuple or list of constants), unary minus, parentheses, column names and
constants (strings, numbers, ``True``/``true``, ``False``/``false``). Anything else (calls, attributes, subscripts,
arithmetic) is an error. The expression is parsed with :mod:`ast` and walked here; it is never evaluated by Python.
Column names other than the clip table's are swapped for placeholder names before parsing, outside string literals
only, so ``/`` never reaches the parser as a division.

Comparisons follow numpy: NaN (a human clip's unknown height) compares false to everything. ``not``, ``and`` and
``or`` take conditions or boolean columns; a number or string column there is an error that says to compare it.
"""

from __future__ import annotations

import ast
import keyword
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.layout import clip_columns

_STRING = re.compile(r"""'(?:[^'\\\n]|\\.)*'|"(?:[^"\\\n]|\\.)*\"""")
"""A string literal (single or double quotes, backslash escapes)."""
_PATH = re.compile(r"(?<![\w./])[A-Za-z_]\w*(?:/[\w.]+)+")
"""Something written as a column path: name/name..."""
_PLACEHOLDER = "_limmt_column_{}"
_PLACEHOLDERS = re.compile(r"_limmt_column_\d+\b")
"""A whole placeholder in unparsed source: `_limmt_column_1` must not match inside `_limmt_column_10`."""
_BLANKS = str.maketrans("\n\r\t", "   ")
"""Line breaks and tabs read as spaces: an expression is one line, and its caret lines up under it."""
_ALLOWED = ("comparisons (== != < <= > >=, in / not in (constants...)), and, or, not, unary minus, parentheses, "
            "column names and constants")
_BOOLEANS = {"true": True, "false": False}
"""Lower-case booleans, as a shell user writes them."""
_SHORT_NAME = re.compile(r"[A-Za-z_][\w.=-]*(?:/[\w.=-]+)*")
"""What a shorter name of a column must look like: it starts with a letter or _, so ``95`` stays a number."""


class ColumnNames:
    """The names that pick one of ``paths`` (column paths such as ``scores/physics/s_phy``): each path itself, and
    each shorter ending of it in whole parts (``physics/s_phy``, ``s_phy``) that no other path ends with, starts with
    a letter or _ and is no keyword of the language. A path is its own name even where another path ends with it
    (``name`` and ``selections/name``)."""

    def __init__(self, paths: Sequence[str]) -> None:
        self.paths = tuple(paths)
        self._endings: dict[str, list[str]] = {}  # ending -> the paths that end with it
        for path in self.paths:
            parts = path.split("/")
            for count in range(1, len(parts) + 1):
                self._endings.setdefault("/".join(parts[-count:]), []).append(path)
        # name -> the path it picks
        self.names = {ending: owners[0] for ending, owners in self._endings.items()
                      if len(owners) == 1 and _SHORT_NAME.fullmatch(ending) and not keyword.iskeyword(ending)
                      and ending not in _BOOLEANS}
        self.names.update({path: path for path in self.paths})

    def short(self, path: str) -> str:
        """The shortest name of ``path`` (one of :attr:`paths`): its last part unless another path ends with it."""
        parts = path.split("/")
        endings = ("/".join(parts[-count:]) for count in range(1, len(parts) + 1))
        return next(ending for ending in endings if self.names.get(ending) == path)

    def resolve(self, name: str) -> str:
        """The path ``name`` picks.

        Raises:
            LimmtError: :meth:`problem`'s message when it picks none.
        """
        if name not in self.names:
            raise LimmtError(self.problem(name))
        return self.names[name]

    def problem(self, name: str) -> str:
        """Why ``name`` picks no column: the paths it could be, or, for a name no path ends with, every path."""
        owners = self._endings.get(name, [])
        if len(owners) > 1:
            return f"column {name!r} is ambiguous: {' or '.join(owners)}"
        return f"unknown column {name!r}; columns: {', '.join(self.paths)}"


@dataclass(frozen=True)
class WhereColumns:
    """The columns an expression on a store may name (see the module), and the derived ones it may not, with why."""

    clip: tuple[str, ...]  # one-value clips/ columns
    derived: tuple[str, ...]  # (N,) derived columns that cover every clip
    selections: tuple[str, ...]  # selections/<name>
    unusable: dict[str, str]  # path -> why: (N, D) columns, columns covering fewer clips
    names: ColumnNames

    def read(self, corpus: Corpus, path: str) -> np.ndarray:
        """The (N,) values of the column at ``path`` (one of :attr:`names`' paths); a selection's as booleans."""
        if path in self.selections:
            member = np.zeros(corpus.n_clips, dtype=bool)
            member[corpus.read_selection(path.removeprefix("selections/"))] = True
            return member
        return corpus.read_column(path) if path in self.derived else corpus.clip_column(path)


def where_columns(corpus: Corpus) -> list[str]:
    """The paths of the columns a ``--where`` expression on ``corpus`` may name (see :func:`columns_of`)."""
    return list(columns_of(corpus).names.paths)


def columns_of(corpus: Corpus) -> WhereColumns:
    """The columns a ``--where`` expression on ``corpus`` may name: the clip table's one-value columns, the derived
    (N,) columns covering every clip (sorted), then the selections (sorted), with their names."""
    clip = tuple(name for name, (_, row) in clip_columns(corpus.kind, segments=corpus.is_segments,
                                                         mirrored=corpus.is_mirrored).items() if not row)
    derived, unusable = [], {}
    for info in corpus.columns():
        if len(info.shape) != 1:
            unusable[info.path] = f"{info.path} has rows of {info.shape[1:]} values; --where takes (N,) columns"
        elif info.shape[0] != corpus.n_clips:
            unusable[info.path] = (f"{info.path} covers {info.shape[0]} of {corpus.n_clips} clips (clips were added "
                                   f"after it was computed)")
        else:
            derived.append(info.path)
    selections = tuple(f"selections/{info.name}" for info in corpus.selections())
    return WhereColumns(clip, tuple(derived), selections, unusable, ColumnNames((*clip, *derived, *selections)))


def clips_where(corpus: Corpus, expr: str) -> np.ndarray:
    """The (n,) int64 sorted indices of the clips of ``corpus`` for which ``expr`` holds (see the module's docs).

    Raises:
        LimmtError: bad syntax (with the expression and a caret under the fault), something outside the language,
            an unknown or ambiguous column (listing the available ones or the candidates), or a comparison of
            strings with numbers.
    """
    expr = expr.translate(_BLANKS)
    columns = columns_of(corpus)
    text, origin, placeholders = _substitute(expr, columns)
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as error:
        offset = (error.offset or 0) - 1  # 0 when the parser ran off the end
        at = origin[offset] if 0 <= offset < len(origin) else len(expr)
        raise _located(expr, at, "invalid syntax" if error.msg == "invalid syntax" else
                       f"invalid syntax: {error.msg}") from None
    except (RecursionError, MemoryError, ValueError) as error:
        raise LimmtError(f"--where {expr!r}: cannot be parsed ({type(error).__name__})") from None
    mask = _Evaluator(corpus, expr, origin, placeholders, columns).condition(tree.body, "the expression")
    return np.flatnonzero(np.broadcast_to(mask, (corpus.n_clips,))).astype(np.int64)


def _substitute(expr: str, columns: WhereColumns) -> tuple[str, list[int], dict[str, str]]:
    """``expr`` with each column name outside string literals, but the clip table's bare ones, swapped for a
    placeholder name; for each character of the result, its position in ``expr``; and placeholder -> the name as
    written.

    Known names are matched longest first (a path's parts may hold ``.``, ``-`` and ``=``); anything else written as
    a path is an unknown or ambiguous column."""
    known = sorted(set(columns.names.names) - set(columns.clip), key=len, reverse=True)
    known_pattern = re.compile("|".join(rf"(?<![\w./]){re.escape(path)}(?![\w/])" for path in known)) if known else None
    out: list[str] = []
    origin: list[int] = []
    placeholders: dict[str, str] = {}
    by_path: dict[str, str] = {}

    def emit(piece: str, at: int, *, spread: bool = True) -> None:
        out.append(piece)
        origin.extend(range(at, at + len(piece)) if spread else [at] * len(piece))

    def code(segment: str, at: int) -> None:
        position = 0
        for hit in known_pattern.finditer(segment) if known_pattern else ():
            unknown(segment[position:hit.start()], at + position)
            emit(segment[position:hit.start()], at + position)
            name = by_path.setdefault(hit.group(), _PLACEHOLDER.format(len(by_path)))
            placeholders[name] = hit.group()
            emit(name, at + hit.start(), spread=False)
            position = hit.end()
        unknown(segment[position:], at + position)
        emit(segment[position:], at + position)

    def unknown(segment: str, at: int) -> None:
        hit = _PATH.search(segment)
        if hit:
            why = columns.unusable.get(hit.group()) or columns.names.problem(hit.group())
            raise _located(expr, at + hit.start(), why)

    position = 0
    for literal in _STRING.finditer(expr):
        code(expr[position:literal.start()], position)
        emit(literal.group(), literal.start())
        position = literal.end()
    code(expr[position:], position)
    return "".join(out), origin, placeholders


def _located(expr: str, at: int, message: str) -> LimmtError:
    """An error about ``expr`` at character ``at``: the message, the expression, a caret under the place."""
    return LimmtError(f"--where (column {at + 1}): {message}\n  {expr}\n  {' ' * at}^")


class _Evaluator:
    """Walks a parsed expression, giving each node's value over every clip: (N,) arrays, or scalars for
    constants."""

    def __init__(self, corpus: Corpus, expr: str, origin: list[int], placeholders: dict[str, str],
                 columns: WhereColumns) -> None:
        self.corpus, self.expr, self.origin = corpus, expr, origin
        self.placeholders, self.columns = placeholders, columns
        self.read: dict[str, np.ndarray] = {}  # columns read so far, by path

    def fail(self, node: ast.AST, message: str) -> LimmtError:
        offset = getattr(node, "col_offset", 0)
        return _located(self.expr, self.origin[min(offset, len(self.origin) - 1)] if self.origin else 0, message)

    def text(self, node: ast.AST) -> str:
        """The expression's own text of ``node`` (column paths as written)."""
        return _PLACEHOLDERS.sub(lambda hit: self.placeholders.get(hit.group(), hit.group()), ast.unparse(node))

    def condition(self, node: ast.AST, role: str) -> np.ndarray | np.bool_:
        """A node that must be a condition: boolean (N,) or a boolean constant."""
        value = self.value(node)
        if np.asarray(value).dtype != np.bool_:
            kind, example = ("strings", '!= ""') if _is_text(value) else ("numbers", "> 0")
            raise self.fail(node, f"{role} must be a condition, but {self.text(node)} is {kind}; compare it, e.g. "
                                  f"{self.text(node)} {example}")
        return value

    def value(self, node: ast.AST) -> np.ndarray | np.generic:
        if isinstance(node, ast.BoolOp):
            parts = [self.condition(part, f"each side of {'and' if isinstance(node.op, ast.And) else 'or'}")
                     for part in node.values]
            return (np.logical_and if isinstance(node.op, ast.And) else np.logical_or).reduce(
                np.broadcast_arrays(*parts))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            return np.logical_not(self.condition(node.operand, "the operand of not"))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            operand = self.value(node.operand)
            if _is_text(operand) or np.asarray(operand).dtype == np.bool_:
                raise self.fail(node, f"unary minus takes a number, not {self.text(node.operand)}")
            return np.negative(operand)
        if isinstance(node, ast.Compare):
            return self.compare(node)
        if isinstance(node, ast.Name):
            return self.column(node)
        if isinstance(node, ast.Constant):
            return self.constant(node)
        what = _what(node.op) if isinstance(node, ast.UnaryOp) else _what(node)
        raise self.fail(node, f"{what} is not allowed; --where takes {_ALLOWED}")

    def constant(self, node: ast.Constant) -> np.generic:
        if isinstance(node.value, bool):
            return np.bool_(node.value)
        if isinstance(node.value, (int, float)):
            return np.float64(node.value) if isinstance(node.value, float) else np.int64(node.value)
        if isinstance(node.value, str):
            return np.str_(node.value)
        raise self.fail(node, f"the constant {node.value!r} is not allowed; use strings, numbers, True or False")

    def column(self, node: ast.Name) -> np.ndarray | np.bool_:
        written = self.placeholders.get(node.id, node.id)
        path = self.columns.names.names.get(written)
        if path is not None:
            if path not in self.read:
                self.read[path] = self.columns.read(self.corpus, path)
            return self.read[path]
        if written in _BOOLEANS:
            return np.bool_(_BOOLEANS[written])
        raise self.fail(node, self.columns.names.problem(written))

    def compare(self, node: ast.Compare) -> np.ndarray | np.bool_:
        result: np.ndarray | np.bool_ = np.True_
        left_node, left = node.left, self.value(node.left)
        for op, right_node in zip(node.ops, node.comparators, strict=True):
            if isinstance(op, (ast.In, ast.NotIn)):
                choices = self.choices(right_node)
                self.check_comparable(node, left_node, left, right_node, choices)
                hit = np.isin(left, choices) if choices.size else np.zeros(np.shape(left), dtype=bool)
                result = result & (hit if isinstance(op, ast.In) else ~hit)
                left_node, left = right_node, choices
                continue
            if type(op) not in _COMPARISONS:
                raise self.fail(node, f"{_what(op)} is not allowed; --where takes {_ALLOWED}")
            right = self.value(right_node)
            self.check_comparable(node, left_node, left, right_node, right)
            result = result & _COMPARISONS[type(op)](left, right)
            left_node, left = right_node, right
        return result

    def choices(self, node: ast.AST) -> np.ndarray:
        """The constants of the tuple or list right of ``in``."""
        if not isinstance(node, (ast.Tuple, ast.List)):
            raise self.fail(node, f"in takes a tuple or list of constants, e.g. (\"a\", \"b\"), not {self.text(node)}")
        values = [self.value(item) if isinstance(item, ast.Constant) or _negative_constant(item) else None
                  for item in node.elts]
        for item, value in zip(node.elts, values, strict=True):
            if value is None:
                raise self.fail(item, f"in takes constants only, not {self.text(item)}")
        texts = {_is_text(value) for value in values}
        if len(texts) > 1:
            raise self.fail(node, f"{self.text(node)} mixes strings and numbers")
        return np.array(values, dtype=np.dtypes.StringDType() if texts == {True} else None)

    def check_comparable(self, node: ast.AST, left_node: ast.AST, left: object, right_node: ast.AST,
                         right: object) -> None:
        if _is_text(left) != _is_text(right) and np.size(right) and np.size(left):
            text, number = (left_node, right_node) if _is_text(left) else (right_node, left_node)
            raise self.fail(node, f"cannot compare {self.text(text)} (strings) with {self.text(number)} (numbers)")


_COMPARISONS = {ast.Eq: np.equal, ast.NotEq: np.not_equal, ast.Lt: np.less, ast.LtE: np.less_equal,
                ast.Gt: np.greater, ast.GtE: np.greater_equal}


def _is_text(value: object) -> bool:
    return np.asarray(value).dtype.kind in "TUS"


def _negative_constant(node: ast.AST) -> bool:
    """``-3``: a constant as Python parses it."""
    return isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) and isinstance(node.operand, ast.Constant)


def _what(node: ast.AST) -> str:
    """What a disallowed node is, in words."""
    names = {ast.Call: "a function call", ast.Attribute: "attribute access", ast.Subscript: "indexing",
             ast.BinOp: "arithmetic", ast.Lambda: "a lambda", ast.IfExp: "if-else", ast.Is: "is",
             ast.IsNot: "is not", ast.NamedExpr: "assignment", ast.Starred: "unpacking", ast.JoinedStr: "an f-string",
             ast.Tuple: "a tuple", ast.List: "a list", ast.Set: "a set", ast.Dict: "a dict", ast.UAdd: "unary plus",
             ast.Invert: "~", ast.ListComp: "a comprehension", ast.GeneratorExp: "a comprehension"}
    return names.get(type(node), type(node).__name__)
