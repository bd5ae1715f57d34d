"""The parameters of key frame extraction (``knoxel.perception.keyframes``), apart from its algorithm.

Their own module so that the config learns the defaults without importing what the algorithm
needs (statsmodels, pandera).
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator


class KeyframeParams(BaseModel):
    """Parameters of key frame extraction: the single place for their defaults."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    target_fps: float = Field(5.0, gt=0, description="frame rate the camera frames are thinned to by skipping frames (Hz), as in the paper; a slower camera is used as it is")
    lowess_window_s: float = Field(1.2, gt=0, description="LWR bandwidth as a time window (s): each smoothed value is a tricube-weighted local linear fit over the kept frames within +-window/2; converted to lowess' frac per demonstration")
    lowess_frac: float | None = Field(None, gt=0, le=1, description="if set, lowess' frac (fraction of a demonstration's kept frames per local fit) used as is instead of lowess_window_s; it then depends on the demonstration's length")
    lowess_iterations: int = Field(0, ge=0, description="lowess robustness iterations (`it`); 0 because the noise is Gaussian and robust reweighting would flatten motion onsets")
    speed_threshold: float = Field(0.07, gt=0, description="noise floor (m/s): a smoothed speed above it is object motion (paper section 4.5)")
    rest_speed: float = Field(0.035, gt=0, description="hysteresis: an OMU triggered by speed_threshold extends over the neighbouring frames (and gaps up to merge_gap_s) while the smoothed speed stays above this (m/s), so it ends when the object is at rest, not when it merely slows down for the set-down; above the worst smoothed noise (~0.017 m/s at sigma 0.0033, ~0.03 at 0.006 with 15 fps)")
    merge_gap_s: float = Field(1.4, ge=0, description="motion frames of one object at most this far apart in time (s) belong to one OMU. Pauses inside one pick-and-place (grip, lift-to-carry, a slow final lowering) leave gaps of up to ~0.8 s in the simulator and ~1.2 s for a very slow set-down; two steps moving the same object leave >= 2 s (1.5 s rest plus gripper times)")
    unseen_gap_s: float = Field(0.5, gt=0, description="a pause longer than this (s) between an object's perceived "
                                "frames is a stretch it was not seen in (hidden under the gripper, behind the arm): "
                                "positions are not smoothed across it, and an object seen again at least "
                                "min_displacement from where it was last seen moved during it")
    min_omu_s: float = Field(0.4, ge=0, description="a run of motion frames spanning less than this (s) is a blip and ignored")
    min_displacement: float = Field(0.02, ge=0, description="a run whose object ends up less than this far (m) from where it started is not a manipulation (noise or a nudge)")
    contained_fraction: float = Field(0.5, gt=0, le=1, description="a run of another object overlapping an OMU by at least this fraction of its own duration belongs to that OMU (the source is the object that travelled furthest)")
    n_average: int = Field(15, ge=1, description="full-rate frames from the key frame on over which object positions are averaged")
    average_s: float | None = Field(None, gt=0, description="if set, key frame positions are averaged over at most this long from the key frame (s) as well as at most n_average frames (None: n_average frames, up to the next OMU). Whatever the window, an object the camera did not perceive in it is where it was last perceived before the key frame (else first after)")
    noise_adaptive: bool = Field(True, description="measure the camera's position noise in the recording (estimate_noise) and, when it exceeds noise_reference_sigma, average the skipped frames into each kept frame, widen the LWR window and average key frame positions over more frames so the smoothed noise stays at the reference level; changes nothing up to the reference")
    noise_reference_sigma: float = Field(0.006, gt=0, description="position noise per axis (m) up to which the defaults are used as they are (the worst camera they are designed for: 0.006 m; the paper's is 0.0033)")
    support_tolerance: float = Field(0.015, gt=0, description="an object whose smoothed bottom is within this (m) of the demonstration's lowest start level, or of the top of an object beneath it, is supported; otherwise, above that level, it hangs in mid-air (airborne) and its pauses do not end a manipulation")
    block_average: bool = Field(False, description="average the full-rate frames around each kept frame (+-half a frame step) instead of skipping them; set by noise_adaptive when the noise is high")

    @model_validator(mode="after")
    def _hysteresis(self) -> "KeyframeParams":
        if self.rest_speed > self.speed_threshold:
            raise ValueError("rest_speed must not exceed speed_threshold")
        return self
