"""Exclusion lists: clips a sampler must not choose, named in a file (PHC publishes such a list for AMASS).

The file is one of:

- text (any other suffix): one name per line; ``#`` starts a comment, blank lines are ignored;
- YAML (``.yaml``, ``.yml``): a list of names;
- a pickle (``.pkl``, ``.pickle``): a list, tuple or set of names, or a dict whose keys are the names (PHC's
  layout), optionally as numpy string arrays. It is read by an unpickler that refuses every global but the few
  numpy and ``set`` constructors such data needs, so a pickle that would run code is refused, never executed.

A clip matches an entry when its normalised ``name`` equals it, or a trailing part of its normalised ``file`` path
does. Normalising (both sides, :func:`normalise_name`): lower case; ``\\`` becomes ``/``; PHC's leading ``0-`` goes;
a segment's ``[first:end]`` suffix goes (a segment goes with its parent sequence); a motion file extension
(``.npz``, ``.npy``, ``.pkl``, ``.pickle``, ``.bvh``, ``.csv``, ``.c3d``, ``.fbx``) and then AMASS's ``_poses`` or
``_stageii`` go from the last component; the path components are joined with ``_``, as PHC joins them. So
``CMU/01/01_01_poses.npz``, ``0-CMU_01_01_01_poses`` and ``01_01_poses`` all name the AMASS clip read from
``.../CMU/01/01_01_poses.npz`` (whose name is ``01_01_poses``).
"""

from __future__ import annotations

import hashlib
import pickle
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator
from pydantic_core import PydanticCustomError

from limmt.formats.pickled import RefusedPickle, load_data_pickle

if TYPE_CHECKING:  # the store is only handed in
    from limmt.formats.corpus import Corpus

YAML_SUFFIXES = (".yaml", ".yml")
PICKLE_SUFFIXES = (".pkl", ".pickle")
MOTION_EXTENSIONS = (".npz", ".npy", ".pkl", ".pickle", ".bvh", ".csv", ".c3d", ".fbx")
"""File extensions :func:`normalise_name` strips from a name's last component."""
SEQUENCE_SUFFIXES = ("_poses", "_stageii")
"""AMASS's SMPL+H and SMPL-X file stem endings, stripped after the extension."""
_SEGMENT = re.compile(r"\[\d+:\d+\]$")
def normalise_name(text: str) -> str:
    """The form of a sequence name or path that exclusion entries and clips are compared in (see the module)."""
    key = _SEGMENT.sub("", text.strip().replace("\\", "/").lower()).removeprefix("0-")
    parts = [part for part in key.split("/") if part not in ("", ".")]
    if not parts:
        return ""
    last = parts[-1]
    last = next((last.removesuffix(ext) for ext in MOTION_EXTENSIONS if last.endswith(ext)), last)
    parts[-1] = next((last.removesuffix(end) for end in SEQUENCE_SUFFIXES if last.endswith(end)), last)
    return "_".join(parts)


def clip_keys(name: str, file: str) -> set[str]:
    """Every normalised form an entry may take to match a clip with this ``name`` and ``file``: the name, and each
    trailing part of the file path (the stem alone, its folder and stem, ...)."""
    keys = {normalise_name(name)}
    parts = [part for part in file.replace("\\", "/").split("/") if part not in ("", ".")]
    keys |= {normalise_name("/".join(parts[start:])) for start in range(len(parts))}
    keys.discard("")
    return keys


def read_names(path: Path) -> tuple[list[str], bytes]:
    """The names in an exclusion file (in file order, as written) and the file's bytes.

    Raises:
        ValueError: the file is missing or unreadable, or does not hold names in its suffix's layout (the message
            names the file).
    """
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ValueError(f"exclusion file not found: {path}") from None
    except OSError as error:
        raise ValueError(f"cannot read exclusion file {path}: {error}") from None
    suffix = path.suffix.lower()
    if suffix in PICKLE_SUFFIXES:
        return _pickled_names(path, data), data
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"exclusion file {path} is not UTF-8 text; a pickle must end in "
                         f"{' or '.join(PICKLE_SUFFIXES)}") from None
    if suffix in YAML_SUFFIXES:
        try:
            loaded = yaml.safe_load(text)
        except yaml.YAMLError as error:
            raise ValueError(f"exclusion file {path} is not valid YAML: {error}") from None
        if not isinstance(loaded, list):
            raise ValueError(f"exclusion file {path} holds a YAML {type(loaded).__name__}; expected a list of names")
        return _strings(path, loaded), data
    names = [line.split("#", 1)[0].strip() for line in text.splitlines()]
    return [name for name in names if name], data


def _pickled_names(path: Path, data: bytes) -> list[str]:
    """The names in the pickle ``data`` of ``path``, unpickled without running any code."""
    try:
        loaded = load_data_pickle(data)
    except RefusedPickle as error:
        raise ValueError(f"exclusion file {path} refused: {error}; an exclusion pickle may hold only a list, tuple "
                         f"or set of names or a dict keyed by them (strings or numpy string arrays)") from None
    except (pickle.UnpicklingError, EOFError, ValueError, TypeError, IndexError, KeyError) as error:
        raise ValueError(f"exclusion file {path} is not a readable pickle (truncated or corrupt?): {error}") from None
    if isinstance(loaded, dict):
        loaded = list(loaded)
    elif isinstance(loaded, np.ndarray) and loaded.ndim == 1:
        loaded = loaded.tolist()
    elif isinstance(loaded, set | frozenset):
        loaded = sorted(loaded, key=str)
    if not isinstance(loaded, list | tuple):
        raise ValueError(f"exclusion file {path} holds a {type(loaded).__name__}; expected a list, tuple or set of "
                         f"names or a dict keyed by them")
    return _strings(path, loaded)


def _strings(path: Path, values: list[Any] | tuple[Any, ...]) -> list[str]:
    """``values`` as strings (numpy strings too); an error naming the first that is none."""
    bad = next((value for value in values if not isinstance(value, str)), None)
    if bad is not None:
        raise ValueError(f"exclusion file {path}: every entry must be a name (a string), found "
                         f"{type(bad).__name__} {bad!r}")
    return [str(value) for value in values]


def _error(message: str) -> PydanticCustomError:
    # A custom error carries the message as it is (a ValueError gets "Value error, " put in front); passed as context,
    # since pydantic would read braces in the message as placeholders.
    return PydanticCustomError("exclusion", "{message}", {"message": message})


class Exclusion(BaseModel):
    """Clips not to choose: those a file of sequence names names (text, YAML list or pickle; see
    :mod:`limmt.stages.select.exclusion` for the layouts and how names match clips)."""

    model_config = ConfigDict(extra="forbid")

    names_file: Path = Field(description="text (one name per line, # comments), a YAML list (.yaml/.yml) or a pickle "
                                         "(.pkl/.pickle: a list/set of names or a dict keyed by them, e.g. PHC's "
                                         "AMASS list); relative to where limmt runs")
    digest: str | None = Field(None, description="sha256 of the file's content (16 hex digits), filled in when the "
                                                 "config is read, so that editing the list re-runs the selection; "
                                                 "given, the file must still have it")
    _names: tuple[str, ...] = PrivateAttr(())

    @model_validator(mode="after")
    def _read(self) -> Exclusion:
        try:
            names, data = read_names(self.names_file)
        except ValueError as error:
            raise _error(str(error)) from None
        digest = hashlib.sha256(data).hexdigest()[:16]
        if self.digest is not None and self.digest != digest:
            raise _error(f"exclusion file {self.names_file} changed: its content's digest is {digest}, not the "
                         f"{self.digest} given")
        self.digest = digest
        self._names = tuple(names)
        return self

    @property
    def names(self) -> tuple[str, ...]:
        """The entries of the file, as written, in file order."""
        return self._names


@dataclass(frozen=True)
class ExclusionMatch:
    """How an exclusion list met a store.

    Attributes:
        names_file: the list's file.
        digest: the sha256 of its content (16 hex digits).
        entries: how many distinct (normalised) names it holds.
        excluded: (N,) bool per clip of the store: whether the list names it.
        unmatched: the normalised names that match no clip of the store, sorted.
    """

    names_file: Path
    digest: str
    entries: int
    excluded: np.ndarray
    unmatched: tuple[str, ...]


def match_exclusion(corpus: Corpus, exclusion: Exclusion) -> ExclusionMatch:
    """Which clips of ``corpus`` the list names, by their ``name`` and ``file`` columns (see the module)."""
    entries = {normalise_name(name) for name in exclusion.names} - {""}
    matched: set[str] = set()
    excluded = np.zeros(corpus.n_clips, dtype=bool)
    names, files = corpus.clip_column("name").tolist(), corpus.clip_column("file").tolist()
    for index, (name, file) in enumerate(zip(names, files, strict=True)):
        hits = clip_keys(name, file) & entries
        if hits:
            excluded[index] = True
            matched |= hits
    return ExclusionMatch(exclusion.names_file, str(exclusion.digest), len(entries), excluded,
                          tuple(sorted(entries - matched)))
