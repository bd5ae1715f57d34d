from __future__ import annotations

import io

import matplotlib.image as mpimg

from knoxel.figures.concepts import concept_figure
from knoxel.learn import learn

from .synthetic import experiment1_demos, experiment2_demos, knoxels_of, origin_demos


def _png(k):
    r = learn(k)
    data = concept_figure(k, r.memberships, r.clusters, r.projections)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return mpimg.imread(io.BytesIO(data)), r


def test_figure_one_panel_per_chosen_projection():
    for demos in (experiment1_demos, experiment2_demos, origin_demos):
        img, r = _png(knoxels_of(demos(), seed=1))
        assert r.projections["chosen"].sum() == 1
        assert img.shape[1] == 550  # 5.5 in x 100 dpi per panel


def test_figure_without_concepts():
    demos = origin_demos(distractor=False)
    demos[1].steps = [("move", "blue_cube_2", (-0.10, 0.25))]
    img, r = _png(knoxels_of(demos, seed=1))
    assert r.concepts.empty and img.shape[0] > 100
