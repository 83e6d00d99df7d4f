"""The limmt corpus (a Zarr v3 store) and the readers and writers of outside motion formats."""

from limmt.formats.base import MotionFormat
from limmt.formats.clip import Clip, robot_clip
from limmt.formats.corpus import FORMAT_VERSION, ColumnInfo, Corpus, CorpusWriter, SelectionInfo
from limmt.formats.producer import Producer

__all__ = ("FORMAT_VERSION", "Clip", "ColumnInfo", "Corpus", "CorpusWriter", "MotionFormat", "Producer",
           "SelectionInfo", "robot_clip")
