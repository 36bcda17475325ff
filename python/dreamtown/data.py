"""``dreamtown.data``: collected datasets as training batches for PyTorch.

``Sequences`` is the trainer's own sampler and loader (learning/data/sequences.h):
the same windows, order, cleaning (only frames the cleaning rule kept;
standstill windows thinned as the preset says) and background read-ahead as
``dreamtown train``, its batches handed to numpy without a copy.
"""

from . import _core


class Sequences:
    """Windows of T frames of a dataset, B at a time, as numpy arrays.

    ``paths``: dataset directories (each holds manifest.json), read one after
    the other as ``train --data A,B`` does. ``fields``: per-frame datasets of
    the episode file, given as stored, each ``(B, T, frame shape...)`` in the
    file's dtype, e.g. ``cameras/front/rgb`` u8 (B, T, H, W, 3). What the
    expert chose and the vehicle drove with (``expert/action``,
    ``expert/control``, ``expert/steer_noise``, ``ego/applied_action``) is
    the choice made from frame t (stored at t + 1), as the trainer and
    ``Env``'s ``obs["expert"]`` give it. ``model_arrays=True`` adds
    ``batch["model"]``: the arrays the C++ model trains on (images resized to
    ``image_size`` in [0, 1], route map, speed, actions, BEV bits, centre,
    offset). Every batch has ``windows`` (B x 2: episode index, first frame).

    ``preset`` takes the sequence settings, batch size and seed of a model
    preset (``dreamtown list presets``), with ``overrides`` as ``--set``;
    arguments given explicitly win. Iterating yields ``batches`` batches
    (None: without end, epoch after epoch, as training draws them).
    """

    def __init__(self, paths, sequence_length=None, batch_size=None, seed=None,
                 fields=("cameras/front/rgb", "route_map", "ego/speed", "expert/action"),
                 frequency_hz=None, image_size=None, standstill_keep=None,
                 model_arrays=False, preset="tiny", overrides=(), batches=None,
                 workers=2, prefetch=4):
        if isinstance(paths, (str, bytes)) or not hasattr(paths, "__iter__"):
            paths = [paths]
        paths = [str(p) for p in paths]
        if not paths:
            raise ValueError("Sequences: give at least one dataset directory")
        spec = _core.sequence_spec(str(preset), [str(o) for o in overrides])

        def pick(value, key):
            return spec[key] if value is None else value

        self.sequence_length = int(pick(sequence_length, "sequence_length"))
        self.batch_size = int(pick(batch_size, "batch_size"))
        self.seed = int(pick(seed, "seed"))
        self.frequency_hz = float(pick(frequency_hz, "frequency_hz"))
        h, w = pick(image_size, "image_size")
        self.fields = [str(f) for f in fields]
        if self.sequence_length < 1 or self.batch_size < 1:
            raise ValueError("Sequences: sequence_length and batch_size must be >= 1")
        if batches is not None and int(batches) < 0:
            raise ValueError("Sequences: batches must be >= 0 or None")
        self.batches = None if batches is None else int(batches)
        self._args = dict(
            dirs=",".join(paths), sequence_length=self.sequence_length,
            frequency_hz=self.frequency_hz, batch_size=self.batch_size, seed=self.seed,
            fields=self.fields, model_arrays=bool(model_arrays), height=int(h), width=int(w),
            standstill_keep=float(pick(standstill_keep, "standstill_keep")),
            standstill_speed=float(spec["standstill_speed"]),
            depth=bool(model_arrays and spec["depth"]),
            semantic=bool(model_arrays and spec["semantic"]),
            workers=int(workers), prefetch=int(prefetch))
        self._loader = _core.SequenceLoader(**self._args)

    @property
    def windows(self):
        """Windows in one epoch."""
        return self._loader.windows

    @property
    def stride(self):
        """Dataset frames between a window's frames (dataset rate / frequency_hz)."""
        return self._loader.stride

    @property
    def episodes(self):
        """The episode files, in the order ``windows[:, 0]`` indexes."""
        return self._loader.episodes

    def next_batch(self):
        """The next batch in the sampler's order."""
        return self._loader.next()

    def __iter__(self):
        # Each iteration starts over from the seed, as a new training run would.
        loader = _core.SequenceLoader(**self._args)
        n = 0
        while self.batches is None or n < self.batches:
            yield loader.next()
            n += 1

    def __len__(self):
        if self.batches is None:
            raise TypeError("Sequences without `batches` has no length (it runs without end)")
        return self.batches


def _make_torch_sequences():
    try:
        import torch
    except ImportError:
        raise ImportError("dreamtown.data.TorchSequences needs torch: "
                          "apt install python3-torch") from None
    import numpy as np

    def to_torch(tree):
        if isinstance(tree, dict):
            return {k: to_torch(v) for k, v in tree.items()}
        return torch.from_numpy(tree if tree.flags.writeable else np.array(tree))

    class TorchSequences(torch.utils.data.IterableDataset):
        """``Sequences`` as a ``torch.utils.data.IterableDataset`` of tensor dicts.

        Takes ``Sequences``' arguments. The sampler makes the batches, so give
        it to a ``DataLoader`` with ``batch_size=None``. Arrays become tensors
        through ``torch.from_numpy``; the read-only file fields are copied
        once on the way, as torch tensors are writable.
        """

        def __init__(self, *args, **kwargs):
            super().__init__()
            self.sequences = Sequences(*args, **kwargs)

        def __iter__(self):
            for batch in self.sequences:
                yield to_torch(batch)

        def __len__(self):
            return len(self.sequences)

    return TorchSequences


def __getattr__(name):
    # torch is imported only when TorchSequences is asked for: importing it
    # takes seconds, and numpy users need none of it.
    if name == "TorchSequences":
        cls = _make_torch_sequences()
        globals()["TorchSequences"] = cls
        return cls
    raise AttributeError(f"module 'dreamtown.data' has no attribute {name!r}")
