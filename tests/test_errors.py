from __future__ import annotations

from limmt.errors import LimmtError, MotionFileError, SpecError, UnknownChoiceError


def test_unknown_choice_lists_sorted_choices_and_is_a_key_error():
    error = UnknownChoiceError("format", "bvh", ["unitree_csv", "gmr_pkl"])
    assert str(error) == "unknown format 'bvh'; choose one of: gmr_pkl, unitree_csv"
    assert isinstance(error, KeyError) and isinstance(error, LimmtError)
    assert str(UnknownChoiceError("tracker", "x", [])).endswith("(none registered)")


def test_file_and_spec_errors_lead_with_the_location():
    assert str(MotionFileError("a/b.csv", "empty file")) == "a/b.csv: empty file"
    error = SpecError("s.yaml", [(2, 3, "unknown key 'x'"), (5, 1, "missing required key 'store'")])
    assert str(error).splitlines() == ["s.yaml:2:3: unknown key 'x'", "s.yaml:5:1: missing required key 'store'"]
