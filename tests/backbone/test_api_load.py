"""``knoxel.load`` of a path that is no data dir fails with one clear error naming the path
(issue 22: it handed back an empty result), and still opens a data dir that has only run records."""

from __future__ import annotations

import json

import pytest

import knoxel
from knoxel.errors import InputError, KnoxelError


@pytest.mark.parametrize("make", ["missing", "empty", "a file", "other files"])
def test_a_path_that_is_no_data_dir_is_an_input_error(tmp_path, make):
    path = tmp_path / "d"
    if make == "empty":
        path.mkdir()
    elif make == "a file":
        path.write_text("not a folder")
    elif make == "other files":
        path.mkdir()
        (path / "notes.txt").write_text("my notes")
    with pytest.raises(InputError) as e:
        knoxel.load(path)
    assert isinstance(e.value, KnoxelError) and e.value.exit_code == 2
    message = str(e.value)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    assert not any(path.iterdir()) if make == "empty" else True  # nothing was written to it


def test_a_data_dir_with_run_records_opens(tmp_path):
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "0001.json").write_text(json.dumps({"artifacts": {}, "stages": []}))
    d = knoxel.load(tmp_path)
    assert d.artifacts == []
