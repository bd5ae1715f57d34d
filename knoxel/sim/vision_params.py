"""Parameters of the robot's camera (``knoxel.sim.vision``): the single place for their defaults."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class VisionParams(BaseModel):
    """The desk cameras as the demonstrations and the learning robot use them.

    ``model="rendered"``: every frame is an RGB-D image rendered by pybullet's
    TinyRenderer at each desk camera (``World.desk_camera``) and measured
    (``knoxel.sim.vision.measure``). ``model="eq2"``: the paper's eq. (2), the simulator's true
    centres plus Gaussian noise of the scenario's ``vision.sigma`` at the scenario's
    ``vision.fps``: the paper's camera, for reproducing the paper and the noise benchmark.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    model: Literal["rendered", "eq2"] = Field(
        "rendered", description="'rendered': positions measured in rendered depth images; 'eq2': true centres plus "
        "Gaussian noise (the paper's eq. 2, sigma and fps from the scenario's vision block)")
    # 5 Hz is what the key-frame stage keeps (KeyframeParams.target_fps); each extra frame rendered costs
    # ~20-30 ms per desk camera with the Panda in view (docs/benchmarks.md, bench_camera).
    fps: float = Field(5.0, gt=0, le=30, description="rendered camera frame rate (Hz); the demonstrations are recorded "
                       "at the scenario's vision.fps and every round(that / fps)-th recorded state is rendered")
    width: int = Field(320, ge=32, le=1280, description="rendered depth/RGB image width (px)")
    height: int = Field(240, ge=24, le=960, description="rendered depth/RGB image height (px)")
    depth_noise: float = Field(0.001, ge=0, le=0.05, description="std dev of the Gaussian noise of each depth pixel, "
                               "along the camera axis (m)")
    depth_quantum: float = Field(0.001, ge=0, le=0.05, description="depth resolution: each noisy depth is rounded to "
                                 "a multiple of this (m); 0: no rounding")
    min_visible: float = Field(0.25, gt=0, le=1, description="an object is perceived in a frame only when the visible "
                               "part of its top face covers at least this fraction of the face's known area")
    top_band: float = Field(0.004, gt=0, description="an object's pixels within this height (plus three depth_noise) "
                            "below its highest measured point belong to its top face (m)")
    edge_tolerance: float = Field(0.003, gt=0, description="the outermost visible points of an object along a "
                                  "direction are those within this of the outermost one (m); about a pixel at the desk")
    occluder_margin: float = Field(0.008, gt=0, description="a pixel of another body nearer the camera than an object's "
                                   "pixel by more than this hides it (m): the object's outline may go on behind it")
    occluder_reach: int = Field(2, ge=1, le=5, description="an object's pixel borders an occluder when one is within "
                                "this many pixels of it (px)")
    normal_step: int = Field(2, ge=1, le=5, description="a pixel's surface normal is taken from the points this many "
                             "pixels away along its row and column (px)")
    min_up: float = Field(0.85, gt=0, le=1, description="a pixel shows part of an object's top when its normal's "
                          "vertical component is at least this (0.85: within 32 degrees of vertical)")
    min_colour_pixels: int = Field(20, ge=1, description="the learning robot's looks: fewer visible pixels of an "
                                   "object than this in every view and its colour is the mean instead of the median of "
                                   "them (the demonstrations' objects table: sim.min_pixels)")
    cache: bool = Field(True, description="re-render a desk camera only when an object in its view moved, or the "
                        "robot moved while overlapping an object in the image (the objects' pixels are then those a "
                        "render would give, to 0.1 mm; knoxel.sim.desk_cameras); depth noise is drawn afresh every frame")
