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
