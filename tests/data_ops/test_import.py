"""`knoxel import`: the shipped example goes in; broken recordings are refused with one line."""

from __future__ import annotations

import pandas as pd
import pytest
import yaml

from knoxel.store.recordings import RecordingError, import_recording, load_recording
from knoxel.store import Store
from tests.support import knoxel_cli
from tests.data_ops.helpers import FRAMES, OBJECTS, one_line_exit_2, tree


@pytest.fixture(scope="module")
def example_frames() -> pd.DataFrame:
    return pd.read_csv(FRAMES, dtype={"object_id": str})


@pytest.fixture(scope="module")
def example_objects() -> dict:
    return yaml.safe_load(OBJECTS.read_text())


def test_example_imports_as_frames_and_objects_and_twice_writes_nothing(tmp_path):
    data = tmp_path / "data"
    r = knoxel_cli("import", FRAMES, OBJECTS, "--data", data)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("imported: ")
    store = Store(data)
    frames, objects = store.latest("frames"), store.latest("objects")
    assert frames.version == objects.version
    m = store.manifest(objects)
    assert m["stage"] == "import" and m["inputs"] == {} and sorted(m["outputs"]) == ["frames", "objects"]
    assert [d["id"] for d in m["params"]["desks"]] == ["desk1", "desk2"] and m["params"]["desk_height"] == 0.75
    df = store.load(frames)
    assert sorted(df["demo"].unique()) == [0, 1] and len(df) == len(pd.read_csv(FRAMES))
    obj = store.load(objects)
    assert len(obj) == 8 and set(obj["desk"]) == {"desk1"}
    prism = obj.set_index("object_id").loc["yellow_prism_2"]
    assert prism["size_y"] == pytest.approx(0.05 * 3 ** 0.5 / 2)
    assert store.current("frames") == frames  # the import's run record makes them current
    before = tree(data / "frames.parquet")
    again = knoxel_cli("import", FRAMES, OBJECTS, "--data", data)
    assert again.returncode == 0 and again.stdout.startswith("already imported"), again.stdout
    assert tree(data / "frames.parquet") == before and len(store.versions("objects")) == 1


def _write_bad(tmp_path, frames: pd.DataFrame | None, objects_text: str | None, example_frames, example_objects):
    f, o = tmp_path / "frames.csv", tmp_path / "objects.yaml"
    (example_frames if frames is None else frames).to_csv(f, index=False)
    o.write_text(yaml.safe_dump(example_objects, sort_keys=False) if objects_text is None else objects_text)
    return f, o


BAD_CLI = {
    "missing column": (lambda fr: fr.drop(columns=["z"]), None, "column z: missing"),
    "NaN": (lambda fr: fr.assign(x=fr["x"].where(fr.index != 7)), None, "line 9, column x: empty or NaN value"),
    "undeclared object": (lambda fr: fr.assign(object_id=fr["object_id"].replace("blue_cube_1", "ghost")), None,
                          "object 'ghost' of demo 0 is not declared"),
    "broken YAML": (None, "desks: [ {id: desk1, xy: [0, 0]\ndemonstrations: -\n", "YAML syntax error"),
}


@pytest.mark.parametrize("case", list(BAD_CLI))
def test_bad_recording_is_one_line_exit_2_and_writes_nothing(case, tmp_path, example_frames, example_objects):
    edit, objects_text, message = BAD_CLI[case]
    f, o = _write_bad(tmp_path, edit(example_frames.copy()) if edit else None, objects_text,
                      example_frames, example_objects)
    data = tmp_path / "data"
    r = knoxel_cli("import", f, o, "--data", data)
    one_line_exit_2(r)
    assert message in r.stderr, r.stderr
    assert tree(data) == {}


def _objects(example_objects, edit) -> dict:
    doc = yaml.safe_load(yaml.safe_dump(example_objects))
    edit(doc)
    return doc


BAD_INPROCESS = {
    "unknown shape": (None, lambda d: d["demonstrations"][1]["objects"][2].update(shape="sphere"),
                      "demonstrations[1].objects[2].shape: 'sphere' is not one of"),
    "unknown desk": (None, lambda d: d["demonstrations"][0]["objects"][0].update(desk="desk9"),
                     "demonstrations[0].objects[0].desk: unknown desk 'desk9'"),
    "unknown key": (None, lambda d: d["desks"][0].update(colour="red"), "desks[0].colour: unknown key"),
    "pallet without capacity": (None, lambda d: d["demonstrations"][0]["objects"][0].update(
        shape="pallet", size=[0.2, 0.2, 0.02]), "demonstrations[0].objects[0]: a pallet needs a capacity"),
    "time goes back": (lambda fr: fr.assign(time=fr["time"].where(fr.index != 40, 0.0)), None,
                       "line 42, column time: time of object"),
    "undeclared demo": (lambda fr: fr.assign(demo=fr["demo"].replace(1, 5)), None, "demonstration 5 is not declared"),
    "not a number": (lambda fr: fr.astype({"y": object}).assign(y=lambda t: t["y"].where(t.index != 3, "abc")), None,
                     "line 5, column y: 'abc' is not a finite number"),
    "unknown column": (lambda fr: fr.assign(confidence=1.0), None, "column confidence: unknown column"),
    "duplicate row": (lambda fr: pd.concat([fr.iloc[:1], fr], ignore_index=True), None, "appears twice in frame 0"),
}


@pytest.mark.parametrize("case", list(BAD_INPROCESS))
def test_bad_recording_names_where(case, tmp_path, example_frames, example_objects):
    edit_frames, edit_objects, message = BAD_INPROCESS[case]
    f, o = tmp_path / "frames.csv", tmp_path / "objects.yaml"
    (edit_frames(example_frames.copy()) if edit_frames else example_frames).to_csv(f, index=False)
    o.write_text(yaml.safe_dump(_objects(example_objects, edit_objects) if edit_objects else example_objects))
    data = tmp_path / "data"
    with pytest.raises(RecordingError) as e:
        import_recording(Store(data), f, o)
    assert message in str(e.value) and "\n" not in str(e.value), str(e.value)
    assert tree(data) == {}


def test_parquet_frames_import_like_csv(tmp_path, example_frames):
    f = tmp_path / "frames.parquet"
    example_frames.to_parquet(f)
    a = import_recording(Store(tmp_path / "a"), f, OBJECTS)
    b = import_recording(Store(tmp_path / "b"), FRAMES, OBJECTS)
    sa, sb = Store(tmp_path / "a"), Store(tmp_path / "b")
    pd.testing.assert_frame_equal(sa.load(a.refs["frames"]), sb.load(b.refs["frames"]))


def test_shipped_objects_file_is_valid():
    rec = load_recording(OBJECTS)
    assert len(rec.demonstrations) == 2 and rec.desks[0].id == "desk1"
