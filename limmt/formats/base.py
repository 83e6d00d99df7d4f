"""The interface of a motion-file format plugin: recognise a file, read its clips, and (optionally) write one."""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, ClassVar

from limmt.errors import LimmtError, MotionFileError
from limmt.formats.clip import Clip, robot_clip
from limmt.robot import RobotSpec


class MotionFormat(ABC):
    """A reader (and writer, where the format is simple) of one kind of motion file.

    Subclasses set ``name`` (what ``--format`` takes), ``suffixes`` (lower-case, with the dot) and ``description``,
    and implement :meth:`read`; :meth:`sniff` refines detection among formats that share a suffix.
    """

    name: ClassVar[str]
    suffixes: ClassVar[tuple[str, ...]]
    description: ClassVar[str] = ""
    version: ClassVar[str] = "1"

    def sniff(self, path: Path) -> bool:
        """Whether ``path`` looks like this format; called only for files with one of ``suffixes``."""
        return True

    @abstractmethod
    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        """The clips in ``path``, with qpos in the robot's joint order and w,x,y,z root quaternions.

        Raises:
            MotionFileError: naming the file and what is wrong with it.
        """

    @property
    def can_write(self) -> bool:
        return type(self).write is not MotionFormat.write

    def write(self, clip: Clip, path: Path, robot: RobotSpec) -> None:
        """Write one clip to ``path`` in this format."""
        raise NotImplementedError(f"format {self.name!r} has no writer")


def clip_from_file(path: Path, robot: RobotSpec, **parts: Any) -> Clip:
    """``robot_clip`` for a clip read from ``path`` (named after its stem); any problem becomes a
    ``MotionFileError``."""
    try:
        return robot_clip(robot, name=path.stem, file=str(path), **parts)
    except (ValueError, TypeError, LimmtError) as error:
        raise MotionFileError(path, str(error)) from None
