"""The spec: one YAML file that says what ``limmt apply`` does, checked against the components plugins registered.

A stage names its component with ``type:``; the stage's other keys are validated by that component's pydantic
``Config``. The model is built from the registry at validation time, so a plugin's options are checked exactly as the
built-ins' are, and every problem in a file is reported at once, each at its line and column::

    corpus:
      source: {type: files, paths: [data/*.csv], format: unitree_csv}
    transform:
      - {type: segment, frames: 576}
    score: {type: physics, threshold: 90}
    select:
      main: {type: wfps, ratio: auto}
    export:
      - {type: beyondmimic_npz, selection: main}
    report: {}
    sweep:
      select.main.ratio: [0.03, 0.1]

Paths in a spec are relative to the directory ``limmt apply`` runs in, except export and report outputs, which are
relative to the run's directory (so each run of a sweep writes its own).
"""

from __future__ import annotations

import copy
import itertools
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    WithJsonSchema,
    create_model,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from limmt.errors import LimmtError, PluginError, SpecError, UnknownChoiceError
from limmt.pipeline import yamlpos
from limmt.pipeline.executor import DaskExecutorSpec, LocalExecutorSpec
from limmt.pipeline.spec_errors import OWN, OWN_AT_TYPE, locate
from limmt.plugins import get_registry
from limmt.plugins.registry import KIND_SINGULAR, Component, Registry
from limmt.retarget.retargeter import RetargetConfig
from limmt.stages.select.sampler import inputs_needed

STAGE_KINDS = {"score": "scorers", "embed": "embedders", "select": "samplers", "track": "trackers"}
"""The registry kind whose components each stage's ``type:`` names."""



class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class FilesSource(_Strict):
    """Ingest motion files: glob patterns, read as ``format`` (``auto``: by suffix and sniffing)."""

    type: Literal["files"]
    paths: list[str] = Field(min_length=1, description="files, folders (searched recursively) and glob patterns")
    format: str = Field(default="auto", description="a format of `limmt plugins`; auto: by suffix and content")
    source: str | None = Field(default=None, description="dataset label stored with each clip")
    split: str = Field(default="train", description="split label stored with each clip")
    strict: bool = Field(default=False, description="fail on the first unreadable file instead of skipping it")
    trust_pickles: bool = Field(default=False, description="unpickle motion pickles (GMR pkl, PHUMA npy) whatever they "
                                                           "hold; unpickling can run code")
    body_model: Path | None = Field(default=None, description="licensed SMPL-family model files for human sources' "
                                                              "exact shapes; default: the mean shape")


class SyntheticSource(_Strict):
    """Generate the built-in synthetic G1 corpus (``limmt corpus synth``): behaviours with labelled artifacts."""

    type: Literal["synthetic"]
    clips: int = Field(ge=1, description="how many clips to make")
    seed: int = Field(default=0, description="the same seed gives the same clips")
    fps: float = Field(default=30.0, ge=1.0, description="frame rate")
    artifact_share: float = Field(default=0.3, ge=0.0, le=1.0, description="share of clips with one artifact")


class CorpusSection(_Strict):
    """The corpus store every stage reads and writes, and where its clips come from."""

    store: Path | None = Field(default=None, description="default: corpus.zarr in the run directory")
    source: FilesSource | SyntheticSource | None = Field(
        default=None, description="what to build the store from; none: the store exists already")


class Export(_Strict):
    """Write a selection (all kept clips when ``selection`` is not given) to ``out`` (relative to the run
    directory; default ``exports/<selection>-<type>``) in format ``type``; the format's write options come beside."""

    type: str
    out: Path | None = Field(default=None, description="the folder, relative to the run directory")
    selection: str | None = Field(default=None, description="a name under select:; default: every kept clip")
    force: bool = Field(default=False, description="replace another export (another format, selection or store) the "
                                                   "folder holds; one of the same is replaced anyway, as an update")

    @property
    def folder(self) -> Path:
        return self.out or Path("exports") / f"{self.selection or 'kept'}-{self.type}"

    @field_validator("selection")
    @classmethod
    def _known_selection(cls, value: str | None, info: ValidationInfo) -> str | None:
        return _known_selections(value, info)

    @field_validator("out")
    @classmethod
    def _inside_the_run(cls, value: Path | None) -> Path | None:
        # Each run of a sweep writes its own exports: a path out of the run directory would be shared, or clobber.
        if value is not None and (value.is_absolute() or ".." in value.parts):
            raise _error(f"out {str(value)!r} must be a folder inside the run directory (relative, without '..')")
        return value


class SegmentTransform(_Strict):
    """Cut every clip into fixed-length segments (as ``limmt corpus segment`` does): the paper's 576-frame LaFAN1
    clips, PHUMA's 4 s chunks. The segments share the corpus's frames and are what the later stages score, select
    and export; each records its parent clip and first frame in it."""

    store_name: ClassVar[str] = "segments.zarr"
    """The store it makes, in the run directory."""

    type: Literal["segment"]
    frames: int = Field(ge=1, description="frames per segment (the paper cuts LaFAN1 into 576 at 30 fps)")
    overlap: int = Field(default=0, ge=0, description="frames each segment shares with the one before")
    min_frames: int | None = Field(default=None, ge=1, description="keep a clip's last, shorter segment from this "
                                                                   "many frames; default: half of frames")

    @model_validator(mode="after")
    def _overlap_below_frames(self) -> SegmentTransform:
        if self.overlap >= self.frames:
            raise _error(f"overlap ({self.overlap}) must be below frames ({self.frames})")
        return self


class MirrorTransform(_Strict):
    """Add every clip's mirror image (as ``limmt corpus mirror`` does): the robot reflected in the world x–z plane,
    left and right swapped; the paper trains on AMASS and its mirrored copy. The store holds the clips, then their
    mirrored copies (``clips/mirrored``, ``clips/parent``), each with its original's split."""

    store_name: ClassVar[str] = "mirrored.zarr"
    """The store it makes, in the run directory."""

    type: Literal["mirror"]


TRANSFORMS: dict[str, type[BaseModel]] = {"segment": SegmentTransform, "mirror": MirrorTransform}
"""The transforms a spec's ``transform`` list can hold, by ``type``."""


@dataclass(frozen=True)
class SweepPoint:
    """One run of a sweep: its sub-directory name (e.g. ``ratio=0.03``), the swept values and its validated spec."""

    label: str
    values: dict[str, Any]
    spec: Spec


class RetargetSection(RetargetConfig):
    """Retarget the human motion the source holds (AMASS, LaFAN1 BVH, PHUMA SMPL-X) to the robot: the files go
    into a human store, and whole-body IK turns it into the corpus store the later stages read."""

    robot: str = Field(default="g1", description="the robot to retarget to")
    human_store: Path | None = Field(default=None, description="default: human.zarr beside the corpus store")


class EmbedSection(_Strict):
    """The ``embed`` stage's own key, beside its embedder's settings: the split the embedder trains on."""

    split: str | None = Field(default="train", description="train on the kept clips of this split (null: of every "
                                                           "split); every clip is embedded")


class TrackSection(_Strict):
    """The ``track`` stage's own keys, beside its tracker's settings: which selections to train on, what to test on,
    the seeds and the termination rule of the success rate."""

    selections: list[str] | None = Field(
        default=None, description="selections to train a tracker on, one each; default: every selection of the spec")
    test: str | None = Field(default=None, description="the selection to evaluate on; default: the clips of "
                                                       "`split` that Stage I kept")
    split: str = Field(default="test", description="without `test`, evaluate on the kept clips of this split")
    allow_overlap: bool = Field(default=False, description="allow test clips that are training clips too (and, "
                                                           "with no test split, evaluate on the training clips)")
    seeds: list[int] = Field(default=[0], min_length=1, description="one training and evaluation per seed")
    rule: Literal["phc", "beyondmimic", "twist2"] = Field(
        default="phc", description="termination rule of the success rate (limmt.stages.track.metrics)")

    @field_validator("selections", "test")
    @classmethod
    def _known(cls, value: list[str] | str | None, info: ValidationInfo) -> list[str] | str | None:
        return _known_selections(value, info)


class SplitSection(_Strict):
    """Hold out a share of the corpus's clips as the test split (``limmt corpus split``), whole groups at a time, before
    Stage I: the embedder then trains on ``train`` clips, samplers choose among them, and ``track`` evaluates on the
    ``test`` clips Stage I keeps. A store whose import wrote a split (AMASS's official one) needs ``force`` to be
    split again; without this block that split is used as it is."""

    test: float = Field(gt=0, lt=1, description="share of the clips to hold out, e.g. 0.2")
    by: Literal["file", "source", "clip"] = Field(
        default="file", description="what stays together: every clip of one source file (the segments of one take, a "
                                    "clip and its mirror), of one source, or one clip with its segments and mirror")
    seed: int = Field(default=0, description="the same seed holds out the same groups")
    force: bool = Field(default=False, description="replace a split the store's import wrote (AMASS's official one)")


class ReportSection(_Strict):
    """Write the HTML report (and its JSON summary beside it) into the run directory."""

    out: Path = Field(default=Path("report.html"), description="the HTML file, relative to the run directory")
    title: str | None = Field(default=None, description="default: the run directory")


class Spec(_Strict):
    """A validated spec. ``spec_model`` subclasses it per registry; stage fields then hold component configs."""

    run_dir: Path | None = Field(default=None, description="where the run's outputs go; default runs/<spec name>")
    corpus: CorpusSection = Field(description="the store and where its clips come from")
    executor: LocalExecutorSpec | DaskExecutorSpec | None = Field(
        default=None, description="where per-clip work runs; default: a local process pool, one worker per core")
    retarget: RetargetSection | None = Field(
        default=None, description="human source motion to the robot, before Stage I, e.g. {fps: 30}")
    transform: list[BaseModel] | None = Field(
        default=None, description="what is done to the corpus's clips before Stage I, in order, e.g. "
                                  "[{type: segment, frames: 576}]; the later stages work on what it makes")
    split: SplitSection | None = Field(
        default=None, description="hold out a test split before Stage I, e.g. {test: 0.2}; default: the split the "
                                  "store holds (all train, or AMASS's official one)")
    score: BaseModel | None = Field(default=None, description="Stage I: a scorer, e.g. {type: physics}")
    embed: BaseModel | None = Field(default=None, description="Stage II: an embedder, e.g. {type: pae}")
    select: dict[str, BaseModel] | None = Field(
        default=None, description="Stage III: named selections, each a sampler, e.g. {main: {type: wfps, ratio: auto}}")
    export: list[Export] | None = Field(default=None, description="tracker files of a selection, one entry per export")
    report: ReportSection | None = Field(default=None, description="the HTML report; {} for the defaults")
    track: BaseModel | None = Field(default=None, description="train and evaluate a tracker on a selection")
    sweep: dict[str, list[Any]] | None = Field(
        default=None, description="dotted spec paths to lists of values, e.g. {select.main.ratio: [0.03, 0.1]}: one "
                                  "run per combination, each in its own sub-directory, sharing unaffected stages; "
                                  "'a.b+c.d' sets both paths to each value")

    _points: list[SweepPoint] = PrivateAttr(default_factory=list)

    @property
    def sweep_points(self) -> list[SweepPoint]:
        """The runs the ``sweep`` block expands to, in order (empty without a sweep)."""
        return self._points

    @field_validator("transform")
    @classmethod
    def _one_segmentation(cls, value: list[BaseModel] | None) -> list[BaseModel] | None:
        if sum(block.type == "segment" for block in value or []) > 1:
            raise _error("transform: a segment store's clips cannot be cut again; keep one 'segment' step")
        return value

    @field_validator("export")
    @classmethod
    def _one_export_per_folder(cls, value: list[Export] | None) -> list[Export] | None:
        # Two entries writing one folder would replace each other's files on every run.
        first: dict[Path, int] = {}
        for index, entry in enumerate(value or []):
            if entry.folder in first:
                raise _error(f"export[{index}] writes {entry.folder}, as export[{first[entry.folder]}] does; give one "
                             f"of them another out")
            first[entry.folder] = index
        return value

    @field_validator("sweep")
    @classmethod
    def _sweep_lists(cls, value: dict[str, list[Any]] | None) -> dict[str, list[Any]] | None:
        for key, values in (value or {}).items():
            if not values:
                raise _error(f"sweep {key!r} has no values; give a list of at least one")
            if key.split(".")[0] in ("sweep", "run_dir"):
                raise _error(f"sweep {key!r}: the sweep and run_dir cannot be swept")
        return value


def _error(message: str, kind: str = OWN) -> PydanticCustomError:
    # Passed as context, since pydantic would read braces in the message itself as placeholders.
    return PydanticCustomError(kind, "{message}", {"message": message})


def _known_selections(value: list[str] | str | None, info: ValidationInfo) -> list[str] | str | None:
    """``value`` (a selection name, or several) when each is a key of the spec's ``select`` stage."""
    # The spec's own `select` keys come in the validation context: a field cannot see its parent's siblings.
    names = (info.context or {}).get("selections")
    for name in [value] if isinstance(value, str) else value or []:
        if names is not None and name not in names:
            hint = f"choose one of: {', '.join(sorted(names))}" if names else "the spec has no 'select' stage"
            raise _error(f"unknown selection {name!r}; {hint}")
    return value


def _none_registered(plural: str) -> str:
    return f"no {plural} are registered; install a plugin that provides one"


def _choice(what: str, plural: str, names: list[str], also: tuple[str, ...] = ()) -> Any:
    """A string that must be one of ``also`` or of the registered ``names``."""
    allowed = [*also, *names]

    def check(value: str) -> str:
        if value in allowed:
            return value
        raise _error(str(UnknownChoiceError(what, value, allowed)) if names else _none_registered(plural))

    schema = {"type": "string", "enum": allowed} if allowed else {"not": {}}
    return Annotated[str, AfterValidator(check), WithJsonSchema(schema)]


def _tagged(what: str, plural: str, models: dict[str, type[BaseModel]], label: str | None = None) -> Any:
    """A mapping whose ``type:`` picks the model that validates it, with messages that name ``what`` (an unknown
    type is an unknown ``label``, default "<what> type")."""
    choices = ", ".join(sorted(models))

    def check(value: Any) -> Any:
        # Checked before pydantic's discriminated union, whose own messages do not list the choices.
        if not models:
            raise _error(_none_registered(plural))
        if not isinstance(value, dict):
            raise _error(f"expected a mapping with a 'type' key naming the {what}; choose one of: {choices}")
        if "type" not in value:
            raise _error(f"missing key 'type' naming the {what}; choose one of: {choices}")
        if not isinstance(value["type"], str) or value["type"] not in models:
            raise _error(str(UnknownChoiceError(label or f"{what} type", value["type"], models)), OWN_AT_TYPE)
        return value

    if not models:
        return Annotated[Any, BeforeValidator(check), WithJsonSchema({"not": {}})]
    return Annotated[Union[tuple(models.values())], Field(discriminator="type"), BeforeValidator(check)]  # noqa: UP007


def _config_model(component: Component) -> type[BaseModel]:
    """The component's ``Config`` with a ``type: Literal[name]`` field added (and for a tracker or an embedder, its
    stage's own keys, ``TrackSection`` or ``EmbedSection``)."""
    base = getattr(component.obj, "Config", None) or _Strict
    if not (isinstance(base, type) and issubclass(base, BaseModel)):
        raise PluginError(f"{KIND_SINGULAR[component.kind]} {component.name!r} of plugin {component.plugin!r}: "
                          f"`Config` must be a pydantic BaseModel, got {base!r}")
    sections = {"trackers": TrackSection, "embedders": EmbedSection}
    bases = (sections[component.kind], base) if component.kind in sections else base
    return create_model(f"{KIND_SINGULAR[component.kind]}.{component.name}", __base__=bases,
                        type=(Literal[component.name], ...))


_EXECUTOR = _tagged("executor", "executors", {"local": LocalExecutorSpec, "dask": DaskExecutorSpec})
_TRANSFORM = _tagged("transform", "transforms", TRANSFORMS)


def _export_model(fmt: Any) -> type[BaseModel]:
    """An export entry for format ``fmt``: ``Export``'s keys plus the format's write options."""
    options = getattr(fmt, "WriteOptions", None) or _Strict
    return create_model(f"export.{fmt.name}", __base__=(Export, options), type=(Literal[fmt.name], ...))


def _stage_types(registry: Registry) -> dict[str, Any]:
    """Per stage key, the type that validates its mapping (picked by ``type:`` among the registered components)."""
    return {key: _tagged(KIND_SINGULAR[kind], kind, {c.name: _config_model(c) for c in registry.components(kind)})
            for key, kind in STAGE_KINDS.items()}


def spec_model(registry: Registry | None = None) -> type[Spec]:
    """The ``Spec`` subclass that validates stages against ``registry`` (default: the process-wide one)."""
    if registry is None:
        registry = get_registry()
    formats = registry.names("formats")
    stages = _stage_types(registry)
    sampler = stages["select"]
    files = create_model("FilesSource", __base__=FilesSource,
                         format=(_choice("format", "formats", formats, ("auto",)), "auto"))
    sources = {"files": files, "synthetic": SyntheticSource}
    corpus = create_model("CorpusSection", __base__=CorpusSection,
                          source=(_tagged("source", "sources", sources) | None, None))
    writers = {c.name: _export_model(c.obj) for c in registry.components("formats") if c.obj.can_write}
    export = _tagged("export", "formats with a writer", writers, label="format")
    return create_model(
        "Spec", __base__=Spec, corpus=(corpus, ...),
        executor=(_EXECUTOR | None, None), transform=(list[_TRANSFORM] | None, None),
        score=(stages["score"] | None, None), embed=(stages["embed"] | None, None),
        select=(dict[str, sampler] | None, None), export=(list[export] | None, None),
        track=(stages["track"] | None, None))


def spec_json_schema(registry: Registry | None = None) -> dict[str, Any]:
    """The JSON Schema of a spec, with the components and options ``registry`` provides."""
    return spec_model(registry).model_json_schema()


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise LimmtError(f"spec file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise LimmtError(f"cannot read spec file {path}: {error}") from None


def load_spec(path: str | Path, registry: Registry | None = None) -> Spec:
    """Read and validate the spec file ``path``.

    Raises:
        LimmtError: the file cannot be read.
        SpecError: every problem in the file, each with its line and column.
    """
    path = Path(path)
    return parse_spec(_read(path), path, registry)


def load_stage(path: str | Path, stage: str, registry: Registry | None = None, *,
               required: bool = True) -> Any:
    """The validated ``stage`` block (a key of ``STAGE_KINDS``, e.g. ``score``, or ``executor``; for ``select`` a
    mapping of selection names to sampler blocks) of a YAML file: a whole spec, or a file that holds just that
    block. Other keys of the file are not checked. A file without the block is an error when ``required``, else
    gives None.

    Raises:
        LimmtError: the file cannot be read.
        SpecError: every problem in the block, each with its line and column.
    """
    path = Path(path)
    doc = yamlpos.parse(_read(path))
    problems = list(doc.problems)
    present = isinstance(doc.data, dict) and stage in doc.data
    if not problems and not present:
        if not required:
            return None
        problems.append((1, 1, f"expected a mapping with a '{stage}' key, e.g. '{stage}: {{type: ...}}'"))
    if not problems:
        registry = registry or get_registry()
        stage_type = _EXECUTOR if stage == "executor" else _stage_types(registry)[stage]
        if stage == "select":  # named selections, each with its sampler
            stage_type = dict[str, stage_type]
        model = create_model(f"{stage}-file", __base__=_Strict, **{stage: (stage_type, ...)})
        try:
            return getattr(model.model_validate({stage: doc.data[stage]}, context={"registry": registry}), stage)
        except ValidationError as error:
            problems += [locate(model, doc, e) for e in error.errors()]
    raise SpecError(path, sorted(set(problems)))


def parse_spec(text: str, path: str | Path = "<spec>", registry: Registry | None = None) -> Spec:
    """Validate the spec in ``text``; ``path`` names it in errors. Raises ``SpecError`` with every problem."""
    doc = yamlpos.parse(text)
    problems = list(doc.problems)
    if doc.data is None and not problems:
        problems.append((1, 1, "the spec is empty; expected a mapping with at least a 'corpus' key"))
    elif doc.data is not None and not isinstance(doc.data, dict):
        problems.append((1, 1, f"the top level must be a mapping of stages, not a {type(doc.data).__name__}"))
    elif isinstance(doc.data, dict):
        registry = registry or get_registry()
        model = spec_model(registry)
        select = doc.data.get("select")
        # A `select` that is not a mapping is reported on its own; selections cannot then be checked.
        names = [] if select is None else list(select) if isinstance(select, dict) else None
        try:
            spec = model.model_validate(doc.data, context={"selections": names, "registry": registry})
        except ValidationError as error:
            problems += [locate(model, doc, e) for e in error.errors()]
        else:
            for loc, message in _resolve_embeddings(spec, registry):
                problems.append((*(doc.keys.get(loc) or doc.keys.get(loc[:2]) or (1, 1)), message))
            if spec.sweep:
                spec._points, sweep_problems = _expand_sweep(model, doc, spec.sweep, registry)
                problems += sweep_problems
            if not problems:
                return spec
    raise SpecError(path, sorted(set(problems)))


def _resolve_embeddings(spec: Spec, registry: Registry) -> list[tuple[yamlpos.Loc, str]]:
    """Give each selection that reads an embedding the spec's embedder's (where it names none), and report those
    that name an embedding the spec does not produce, or need one from a spec without an ``embed`` stage."""
    problems = []
    produced = spec.embed.type if spec.embed is not None else None
    for name, block in (spec.select or {}).items():
        if "embedding" not in type(block).model_fields or "embedding" not in inputs_needed(
                registry.get("samplers", block.type).obj, block):
            continue
        loc = ("select", name, "embedding")
        if block.embedding is None and produced is not None:
            block.embedding = produced
        elif block.embedding is None:
            problems.append((loc, f"selection {name!r} ({block.type}) reads an embedding, but the spec has no "
                                  f"'embed' stage; add one (e.g. 'embed: {{type: pae}}')"))
        elif block.embedding != produced:
            made = f"its embed stage makes embeddings/{produced}" if produced else "it has no 'embed' stage"
            problems.append((loc, f"selection {name!r} reads embeddings/{block.embedding}, which the spec does not "
                                  f"produce ({made}); drop 'embedding' to use the spec's embedder"))
    return problems


def _set_at(data: Any, key: str, value: Any) -> str | None:
    """Set the dotted ``key`` of ``data`` to ``value`` in place; the reason when the path does not lead anywhere."""
    parts = key.split(".")
    node = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                return f"{'.'.join(parts[:depth]) or 'the spec'} is a list of {len(node)}; {part!r} is not an index"
            if last:
                node[int(part)] = value
            node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            elif part not in node and depth > 0:  # a nested setting left at its default, e.g. score.terms
                node[part] = {}
            elif not isinstance(node.get(part), dict | list):
                return f"the spec has no mapping at {'.'.join(parts[: depth + 1])!r}"
            node = node[part]
        else:
            return f"{'.'.join(parts[:depth])!r} is not a mapping"
    return None


def _label(values: dict[str, Any]) -> str:
    """A directory name for one sweep point: ``leaf=value`` per swept key (the whole key where leaves clash)."""
    leaves = [key.split("+")[0].split(".")[-1] for key in values]
    parts = [f"{leaf if leaves.count(leaf) == 1 else key}={value}"
             for leaf, (key, value) in zip(leaves, values.items(), strict=True)]
    return re.sub(r"[^A-Za-z0-9._=,+-]", "_", ",".join(parts))


def _expand_sweep(model: type[Spec], doc: yamlpos.Document, sweep: dict[str, list[Any]],
                  registry: Registry) -> tuple[list[SweepPoint], list[yamlpos.Problem]]:
    """Every combination of the swept values, each validated as a spec; problems are reported at the sweep key."""
    points, problems = [], []
    base = {key: value for key, value in doc.data.items() if key != "sweep"}
    for combination in itertools.product(*sweep.values()):
        values = dict(zip(sweep, combination, strict=True))
        data = copy.deepcopy(base)
        failed = False
        for key, value in values.items():
            for path in key.split("+"):  # tied paths take the same value
                if (reason := _set_at(data, path, value)) is not None:
                    problems.append((*doc.keys[("sweep", key)], f"sweep {path!r}: {reason}"))
                    failed = True
        if failed:
            continue
        select = data.get("select")
        try:
            spec = model.model_validate(data, context={"selections": list(select) if isinstance(select, dict)
                                                       else [], "registry": registry})
        except ValidationError as error:
            for e in error.errors():
                where = ".".join(map(str, e["loc"]))
                key = next((k for k in values if any(where.startswith(p) or p.startswith(where)
                                                     for p in k.split("+"))), next(iter(values)))
                problems.append((*doc.keys[("sweep", key)], f"sweep {_label(values)}: {where}: {e['msg']}"))
        else:
            resolved = _resolve_embeddings(spec, registry)
            problems += [(*doc.keys[("sweep", next(iter(values)))], f"sweep {_label(values)}: {message}")
                         for _, message in resolved]
            if not resolved:
                points.append(SweepPoint(_label(values), values, spec))
    return points, problems
