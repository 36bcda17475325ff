"""dreamtown.data: the trainer's sampler, as numpy batches and a torch dataset."""

import numpy as np
import pytest

import dreamtown
from conftest import run_cli

FIELDS = ["cameras/front/rgb", "bev/label", "route_map", "ego/speed", "ego/pose",
          "expert/action", "expert/command"]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    d = tmp_path_factory.mktemp("data") / "d"
    run_cli("collect", "--towns", "Harbor", "--weathers", "ClearNoon", "--episodes", "2",
            "--out", d, "--vehicles", "4", "--walkers", "4", "--parked-per-km", "0",
            "--max-ticks", "60", "--min-usable-s", "0")
    return d


def test_fields_are_the_files_frames_at_the_models_stride(dataset):
    h5py = pytest.importorskip("h5py")
    s = dreamtown.data.Sequences([dataset], sequence_length=3, batch_size=4, seed=0,
                                 fields=FIELDS)
    assert s.stride == 2  # 10 Hz data, the model's 5 Hz
    b = s.next_batch()
    assert b["cameras"]["front"]["rgb"].shape[:2] == (4, 3)
    assert b["cameras"]["front"]["rgb"].dtype == np.uint8
    assert b["expert"]["action"].shape == (4, 3, 2)
    for k in range(4):
        e, start = b["windows"][k]
        with h5py.File(dataset / s.episodes[e], "r") as f:
            for t in range(3):
                i = start + t * s.stride
                for name in FIELDS:
                    # What the expert chose from frame i is stored at i + 1.
                    j = i + 1 if name == "expert/action" else i
                    got = b
                    for part in name.split("/"):
                        got = got[part]
                    assert np.array_equal(got[k, t], f[name][j]), (name, k, t)


def test_same_seed_same_batches_whatever_the_workers(dataset):
    a = dreamtown.data.Sequences(dataset, sequence_length=3, batch_size=2, seed=5,
                                 fields=["ego/pose"], batches=4, workers=1)
    b = dreamtown.data.Sequences(dataset, sequence_length=3, batch_size=2, seed=5,
                                 fields=["ego/pose"], batches=4, workers=3)
    c = dreamtown.data.Sequences(dataset, sequence_length=3, batch_size=2, seed=6,
                                 fields=["ego/pose"], batches=4)
    wa = [x["windows"].tolist() for x in a]
    assert wa == [x["windows"].tolist() for x in b]
    assert wa != [x["windows"].tolist() for x in c]
    assert wa == [x["windows"].tolist() for x in a]  # each iteration starts over
    assert len(a) == 4


def test_the_trainers_arrays_agree_with_the_fields(dataset):
    s = dreamtown.data.Sequences(dataset, sequence_length=3, batch_size=2, seed=0,
                                 fields=["ego/speed", "expert/action", "route_map"],
                                 model_arrays=True, preset="tiny")
    spec = dreamtown._core.sequence_spec("tiny", [])
    assert s.frequency_hz == spec["frequency_hz"]
    b = s.next_batch()
    m = b["model"]
    assert m["image"].shape == (2, 3, 1, 3) + tuple(spec["image_size"])
    assert np.array_equal(m["speed"][..., 0], b["ego"]["speed"])
    assert np.array_equal(m["action"], b["expert"]["action"])
    assert np.allclose(m["route_map"][:, :, 0] * 255, b["route_map"], atol=1e-3)
    assert 0 <= m["image"].min() and m["image"].max() <= 1 and m["image"].std() > 0.05


def test_torch_sequences_in_a_data_loader(dataset):
    torch = pytest.importorskip("torch")
    ds = dreamtown.data.TorchSequences(dataset, sequence_length=3, batch_size=2, seed=0,
                                       fields=["cameras/front/rgb", "expert/action"],
                                       batches=3)
    batches = list(torch.utils.data.DataLoader(ds, batch_size=None, num_workers=0))
    assert len(batches) == 3
    rgb = batches[0]["cameras"]["front"]["rgb"]
    assert isinstance(rgb, torch.Tensor) and rgb.dtype == torch.uint8
    assert rgb.shape[:2] == (2, 3)
    assert batches[0]["expert"]["action"].dtype == torch.float32


def test_bad_arguments_raise_value_error(dataset, tmp_path):
    with pytest.raises(ValueError, match="field 'ego/spead'.*valid: .*ego/speed"):
        dreamtown.data.Sequences(dataset, fields=["ego/spead"])
    with pytest.raises(ValueError, match="manifest"):
        dreamtown.data.Sequences(tmp_path, fields=["ego/speed"])
    with pytest.raises(ValueError, match="tinyy"):
        dreamtown.data.Sequences(dataset, preset="tinyy")


def test_branches_are_read_as_episodes_with_the_actions_they_drove(tmp_path):
    # collect --branches: a branch is an episode file of its own, linked to
    # its parent in the manifest; its windows carry the action it drove.
    import json
    d = tmp_path / "cf"
    run_cli("collect", "--towns", "Harbor", "--weathers", "ClearNoon", "--episodes", "1",
            "--out", d, "--vehicles", "4", "--walkers", "4", "--parked-per-km", "0",
            "--max-ticks", "50", "--min-usable-s", "0", "--branches", "2",
            "--branch-every", "3")
    entries = {e["file"]: e for e in json.loads((d / "manifest.json").read_text())["episodes"]}
    branches = [e for e in entries.values() if e["role"] == "branch"]
    assert sorted(e["branch"] for e in branches) == ["brake", "left"]
    assert all(e["parent"] in entries and e["fork_tick"] == 30 for e in branches)
    s = dreamtown.data.Sequences([d], sequence_length=3, batch_size=8, seed=0,
                                 fields=["ego/applied_action"], batches=None)
    seen = set()
    for _ in range((s.windows + 7) // 8):
        b = s.next_batch()
        for k, (e, start) in enumerate(b["windows"]):
            entry = entries[s.episodes[e]]
            seen.add(entry.get("branch"))
            if entry.get("branch") == "brake" and start >= entry["lead_frames"]:
                assert np.all(b["ego"]["applied_action"][k, :, 0] == -1.0)
    assert seen == {None, "brake", "left"}
