"""The camera model, eq. (2): independent Gaussian noise per axis and frame, reproducible."""

from __future__ import annotations

import numpy as np

from knoxel import schemas
from knoxel.sim import observe


def test_noise_std_matches_sigma(record1, exp1):
    sigma = exp1.vision.sigma
    tp = record1.true_poses
    for d in tp.demo.unique():
        truth = tp[tp.demo == d]
        frames = observe(truth, sigma, seed=11)
        err = frames[["x", "y", "z"]].to_numpy() - truth[["x", "y", "z"]].to_numpy()
        assert np.all(np.abs(err.std(axis=0) / sigma - 1) < 0.10)
        assert np.all(np.abs(err.mean(axis=0)) < 0.1 * sigma)
        # independent across axes
        assert np.all(np.abs(np.corrcoef(err.T) - np.eye(3)) < 0.05)


def test_frames_schema_and_reproducible(record1):
    tp = record1.true_poses
    a = observe(tp, 0.0033, seed=5)
    b = observe(tp, 0.0033, seed=5)
    c = observe(tp, 0.0033, seed=6)
    schemas.Frames.validate(a)
    assert list(a.columns) == ["demo", "frame", "time", "object_id", "x", "y", "z"]
    assert a.equals(b)
    assert not np.allclose(a.x, c.x)
    assert (a[["demo", "frame", "time", "object_id"]].to_numpy() == tp[["demo", "frame", "time", "object_id"]].to_numpy()).all()


def test_zero_sigma_is_exact(record1):
    tp = record1.true_poses
    a = observe(tp, 0.0, seed=1)
    assert np.array_equal(a[["x", "y", "z"]].to_numpy(), tp[["x", "y", "z"]].to_numpy())
