"""The interface of a motion-file format plugin: recognise a file, read its clips, and (optionally) write one."""

from __future__ import annotations

import zipfile
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from limmt.errors import LimmtError, MotionFileError
from limmt.formats.clip import Clip, resample_clip, robot_clip
from limmt.robot.spec import RobotSpec

if TYPE_CHECKING:
    from limmt.human.body_model import BodyModels
    from limmt.human.motion import HumanMotion


class WriteOptions(BaseModel):
    """Settings of a writer. A format with options of its own subclasses this; fields stay flat, typed, documented
    and defaulted, since a spec's export entry takes them as keys beside ``type``, ``out`` and ``selection``."""

    model_config = ConfigDict(extra="forbid")

    fps: float | None = Field(default=None, gt=0, description="frames per second to write, the clip resampled to "
                                                              "this rate; None: the format's default_fps, else the "
                                                              "clip's own")


@dataclass(frozen=True)
class ExportEntry:
    """One clip of an export, as its manifest and a motion-library index list it.

    Attributes:
        file: the file name, relative to the export folder.
        name: the clip's name; ``clip_id`` its stable id in the store; ``source`` its dataset label.
        fps: the rate it was written at; ``frames`` the frames written.
        missing_joints: joints the clip's source did not have (held at 0; PHUMA's writer leaves out the wrists).
    """

    file: str
    name: str
    clip_id: str
    source: str
    fps: float
    frames: int
    missing_joints: tuple[str, ...] = ()


class MotionFormat(ABC):
    """A reader (and writer, where the format is simple) of one kind of motion file.

    Subclasses set ``name`` (what ``--format`` takes), ``suffixes`` (lower-case, with the dot) and ``description``,
    and implement :meth:`read`; :meth:`sniff` refines detection among formats that share a suffix. A writer also sets
    ``quaternion_order`` (of its files), ``default_fps`` where the format or its tracker has a fixed rate, and
    ``WriteOptions`` to a subclass when it has options of its own.
    """

    name: ClassVar[str]
    suffixes: ClassVar[tuple[str, ...]]
    kind: ClassVar[str] = "robot"
    """``"robot"``: files of robot motion, read into clips; ``"human"``: human motion (:class:`HumanFormat`)."""
    description: ClassVar[str] = ""
    version: ClassVar[str] = "1"
    WriteOptions: ClassVar[type[WriteOptions]] = WriteOptions
    default_fps: ClassVar[float | None] = None
    quaternion_order: ClassVar[str] = "wxyz"
    """``"wxyz"`` (scalar first, MuJoCo and the corpus) or ``"xyzw"`` (scalar last), as the format's files hold
    orientations."""

    def sniff(self, path: Path) -> bool:
        """Whether ``path`` looks like this format; called only for files with one of ``suffixes``."""
        return True

    def missing_keys(self, path: Path) -> list[str] | None:
        """The keys of this format (npz arrays, dict fields) that ``path``, a file :meth:`sniff` refused, lacks, so
        that a file no format reads is told the closest format and what it lacks. None (the default) where the
        format cannot tell, or ``path`` is not even its kind of container."""
        return None

    @abstractmethod
    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        """The clips in ``path``, with qpos in the robot's joint order and w,x,y,z root quaternions.

        Raises:
            MotionFileError: naming the file and what is wrong with it.
        """

    @property
    def can_write(self) -> bool:
        return type(self).write is not MotionFormat.write

    def write(self, clip: Clip, path: Path, robot: RobotSpec, options: WriteOptions | None = None) -> None:
        """Write one clip to ``path`` in this format, at the rate :meth:`export_fps` gives (see :meth:`prepare`)."""
        raise NotImplementedError(f"format {self.name!r} has no writer")

    def write_options(self, options: WriteOptions | Mapping[str, Any] | None = None) -> WriteOptions:
        """``options`` as this format's ``WriteOptions`` (its defaults for None), checked.

        Raises:
            LimmtError: naming the format and every bad option.
        """
        if isinstance(options, self.WriteOptions):
            return options
        data = options.model_dump(exclude_unset=True) if isinstance(options, BaseModel) else dict(options or {})
        try:
            return self.WriteOptions.model_validate(data)
        except ValidationError as error:
            problems = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or 'options'}: {e['msg']}"
                                 for e in error.errors())
            raise LimmtError(f"format {self.name!r}: {problems}") from None

    def export_fps(self, clip: Clip, options: WriteOptions) -> float:
        """The rate ``clip`` is written at: the option, else the format's default, else the clip's own."""
        return options.fps or self.default_fps or clip.fps

    def prepare(self, clip: Clip, options: WriteOptions | Mapping[str, Any] | None) -> tuple[Clip, WriteOptions]:
        """What a writer starts with: the checked options and the clip resampled to :meth:`export_fps`."""
        checked = self.write_options(options)
        return resample_clip(clip, self.export_fps(clip, checked)), checked

    def body_names(self, robot: RobotSpec, options: WriteOptions) -> list[str] | None:
        """The bodies, in order, whose poses the written files hold; None for a format of generalized coordinates
        only."""
        return None

    def write_library(self, folder: Path, root: Path, entries: Sequence[ExportEntry]) -> list[str]:
        """Write the motion-library index the format's trackers read, if they read one, into ``folder``.

        Args:
            folder: where the clip files are being written.
            root: the folder they will end up in (an index names it absolutely).
            entries: every clip written, in order.

        Returns:
            The names of the files written (none by default).
        """
        return []


class HumanFormat(MotionFormat):
    """A reader of human motion (AMASS, LaFAN1 BVH, PHUMA SMPL-X): the files hold a human skeleton's motion, which
    becomes robot motion only by retargeting. Subclasses implement :meth:`read_human`."""

    kind: ClassVar[str] = "human"

    @abstractmethod
    def read_human(self, path: Path, body_models: BodyModels | None = None) -> list[HumanMotion]:
        """The human clips in ``path``, in limmt's world (z up, m).

        Args:
            body_models: licensed SMPL-family model files for subjects' exact rest joints (``--body-model DIR``);
                formats without a body model ignore it.

        Raises:
            MotionFileError: naming the file and what is wrong with it.
        """

    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        """Refuses: human motion has no robot joint angles until it is retargeted.

        Raises:
            MotionFileError: always, saying so (a ``LimmtError``, reported per file by an import).
        """
        raise MotionFileError(path, f"holds human motion ({self.name}), not {robot.name} motion: retarget it first "
                                    f"(limmt retarget)")


def clip_from_file(path: Path, robot: RobotSpec, **parts: Any) -> Clip:
    """``robot_clip`` for a clip read from ``path`` (named after its stem); any problem becomes a
    ``MotionFileError``."""
    try:
        return robot_clip(robot, name=path.stem, file=str(path), **parts)
    except (ValueError, TypeError, LimmtError) as error:
        raise MotionFileError(path, str(error)) from None


def npz_names(path: Path) -> set[str] | None:
    """The names of the arrays in the npz archive ``path``, read from its directory without loading any; None for a
    file that is no zip archive."""
    try:
        with zipfile.ZipFile(path) as archive:
            return {name.removesuffix(".npy") for name in archive.namelist()}
    except (zipfile.BadZipFile, OSError):
        return None
