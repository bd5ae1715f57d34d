"""From camera frames to object manipulation units (OMUs) and key frames (paper sections 4.3, 4.5).

Per demonstration and object: frames thinned to ``target_fps``, positions smoothed by LWR, runs of
motion merged into OMUs, a key frame after each, with the camera's noise measured and adapted to.
The method, and why positions (not speeds) are smoothed: docs/design/keyframes.md.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from pandera.typing import Series
from statsmodels.nonparametric.smoothers_lowess import lowess

from knoxel.perception.keyframe_params import KeyframeParams  # re-exported: the stage and the figures read it here
from knoxel.schemas import Frames, Keyframes, Omus
from knoxel.schemas._base import Table, col

AXES = ("x", "y", "z")


class Speeds(Table):
    """Per demonstration, object and kept frame: raw and smoothed speed, motion flag."""

    demo: Series[int] = col("demonstration index", ge=0)
    object_id: Series[str] = col("object id")
    frame: Series[int] = col("camera frame index of the kept frame", ge=0)
    time: Series[float] = col("time (s)", ge=0)
    speed_raw: Series[float] = col("norm of the finite-difference velocity between kept frames (m/s)", ge=0)
    vx: Series[float] = col("velocity of the LWR-smoothed positions, world x (m/s)")
    vy: Series[float] = col("smoothed velocity, world y (m/s)")
    vz: Series[float] = col("smoothed velocity, world z (m/s)")
    speed: Series[float] = col("norm of the smoothed velocity (m/s)", ge=0)
    moving: Series[bool] = col("smoothed speed above the threshold")
    airborne: Series[bool] = col("unsupported in mid-air by the smoothed positions and the objects' extents "
                                 "(always false when no extents were given)")
    seen: Series[bool] = col("the camera perceived the object in this frame; false: a kept frame of a stretch in "
                             "which it was not seen and after which it was seen elsewhere (it moved unseen: its "
                             "speed there is the displacement over the stretch's duration)")


def frame_step(frames_of_demo: pd.DataFrame, target_fps: float) -> int:
    """How many camera frames to advance per kept frame for one demonstration (>= 1)."""
    per_frame = frames_of_demo.drop_duplicates("frame").sort_values("frame")
    if len(per_frame) < 2:
        return 1
    dt = np.median(np.diff(per_frame["time"].to_numpy()) / np.diff(per_frame["frame"].to_numpy()))
    if not np.isfinite(dt) or dt <= 0:
        return 1
    return max(1, int(round(1.0 / (dt * target_fps))))


def _smooth(t: np.ndarray, y: np.ndarray, params: KeyframeParams, kept_fps: float) -> np.ndarray:
    """LWR (lowess, local linear, tricube weights) of y(t), evaluated at t."""
    n = len(t)
    if n < 4:
        return y.copy()
    if params.lowess_frac is not None:
        frac = params.lowess_frac
    else:
        # points within +-window/2 plus the one at the centre; the farthest get weight 0
        frac = min(1.0, (params.lowess_window_s * kept_fps + 1.0) / n)
    return lowess(y, t, frac=frac, it=params.lowess_iterations, delta=0.0, return_sorted=False)


def _block_means(fd: pd.DataFrame, step: int) -> pd.DataFrame:
    """Kept frames of one demonstration with positions averaged over the frames within
    +-step/2 of each (centred, so no time shift); only kept frames the camera delivered."""
    block = np.floor(fd["frame"].to_numpy() / step + 0.5).astype(int)
    means = fd.assign(_block=block).groupby(["object_id", "_block"], sort=False)[list(AXES)].mean()
    kept = fd[fd["frame"] % step == 0].copy()
    idx = pd.MultiIndex.from_arrays([kept["object_id"], kept["frame"] // step])
    kept[list(AXES)] = means.reindex(idx).to_numpy()
    return kept


def adapted(frames: pd.DataFrame, params: KeyframeParams | None = None) -> KeyframeParams:
    """The parameters actually used for ``frames``: ``params`` as they are unless
    ``noise_adaptive`` is on and the measured noise exceeds ``noise_reference_sigma``.

    With measured noise ``s`` above the reference ``s0`` the skipped frames are averaged into
    each kept frame (noise / sqrt(step)), the LWR window grows by ``r**(2/3)`` with
    ``r = s / sqrt(step) / s0`` (the smoothed slope's sd falls like ``W**-1.5``), and key frame
    positions are averaged over ``(s / s0)**2`` times as many frames. Thresholds stay as they
    are: the noise is brought down to what they were set for, not the bar raised above it.
    """
    params = params or KeyframeParams()
    if not params.noise_adaptive:
        return params
    sigma = estimate_noise(frames)
    s0 = params.noise_reference_sigma
    if sigma <= s0:
        return params
    fd = frames[frames["demo"] == frames["demo"].min()]
    step = frame_step(fd, params.target_fps)
    r = max(1.0, sigma / np.sqrt(step) / s0)
    update = dict(noise_adaptive=False, block_average=True,
                  lowess_window_s=params.lowess_window_s * r ** (2 / 3),
                  n_average=int(np.ceil(params.n_average * (sigma / s0) ** 2)),
                  average_s=None if params.average_s is None else params.average_s * (sigma / s0) ** 2)
    if params.lowess_frac is not None:
        update["lowess_frac"] = min(1.0, params.lowess_frac * r ** (2 / 3))
    return params.model_copy(update=update)


def _airborne(smoothed: dict[str, tuple[np.ndarray, np.ndarray]], sizes: pd.DataFrame | None,
              tolerance: float) -> dict[str, np.ndarray]:
    """Per object, per kept frame: does it hang unsupported in mid-air?

    ``smoothed``: object -> (kept frame indices, smoothed xyz). Supported means its bottom is at
    (or below) the lowest bottom of any object at the first kept frame (the desk level: objects
    start on a desk), or on the top of an object whose footprint overlaps its own, or within
    such an object's height (inside a pallet)."""
    out = {o: np.zeros(len(f), dtype=bool) for o, (f, _) in smoothed.items()}
    if sizes is None or not len(smoothed):
        return out
    ext = {str(r.object_id): np.array([r.size_x, r.size_y, r.size_z], float) for r in sizes.itertuples(index=False)}
    if any(o not in ext for o in smoothed):
        return out
    frames = sorted(set().union(*[set(f.tolist()) for f, _ in smoothed.values()]))
    at = {o: dict(zip(f.tolist(), ps)) for o, (f, ps) in smoothed.items()}
    first = frames[0]
    level = min(at[o][first][2] - ext[o][2] / 2 for o in at if first in at[o])
    for o, (f, _) in smoothed.items():
        for k, fr in enumerate(f.tolist()):
            p = at[o][fr]
            bottom = p[2] - ext[o][2] / 2
            if bottom <= level + tolerance:
                continue
            held = False
            for q, pos in at.items():
                if q == o or fr not in pos:
                    continue
                r = pos[fr]
                overlap = (abs(p[0] - r[0]) < (ext[o][0] + ext[q][0]) / 2 and abs(p[1] - r[1]) < (ext[o][1] + ext[q][1]) / 2)
                if overlap and r[2] - ext[q][2] / 2 - tolerance <= bottom <= r[2] + ext[q][2] / 2 + tolerance:
                    held = True
                    break
            out[o][k] = not held
    return out


def object_speeds(frames: pd.DataFrame, params: KeyframeParams | None = None,
                  objects: pd.DataFrame | None = None) -> pd.DataFrame:
    """Raw and LWR-smoothed speed of every object at the kept frames (schema ``Speeds``).

    ``objects``: the objects' extents (``demo``, ``object_id``, ``size_x/y/z``, schema
    ``Objects``); with them, the ``airborne`` column says where an object hangs in mid-air."""
    frames = Frames.validate(frames)
    params = adapted(frames, params)
    out = []
    for demo, fd in frames.groupby("demo", sort=True):
        step = frame_step(fd, params.target_fps)
        kept = _block_means(fd, step) if params.block_average and step > 1 else fd[fd["frame"] % step == 0]
        parts, smoothed = [], {}
        demo_times = _kept_clock(fd, step)
        for obj, fo in kept.groupby("object_id", sort=True):
            part, ps = _object_speeds(fo.sort_values("frame"), demo_times, params)
            parts.append(part.assign(demo=demo, object_id=obj))
            if ps is not None:
                smoothed[str(obj)] = ps
        sizes = None if objects is None else objects[objects["demo"] == demo] if "demo" in objects else objects
        air = _airborne(smoothed, sizes, params.support_tolerance)
        for part in parts:
            obj = str(part["object_id"].iloc[0])
            if obj in air:
                part.loc[part["seen"].to_numpy(), "airborne"] = air[obj]
        out.extend(parts)
    cols = list(Speeds.to_schema().columns)
    df = pd.concat(out, ignore_index=True) if out else pd.DataFrame(columns=cols)
    return Speeds.validate(df[cols])


def _kept_clock(fd: pd.DataFrame, step: int) -> np.ndarray:
    """Times of every kept frame of one demonstration, perceived or not: the camera's clock, from
    the frames it delivered. A frame in which the camera perceived nothing has no row (the arm
    over every object of the desk), yet an object seen again elsewhere after it moved through it."""
    clock = fd.drop_duplicates("frame").sort_values("frame")
    f, t = clock["frame"].to_numpy(float), clock["time"].to_numpy(float)
    if len(f) == 0:
        return t
    kept = np.arange(np.ceil(f[0] / step) * step, f[-1] + 0.5, step)
    return np.union1d(np.interp(kept, f, t), t[f % step == 0])


def _segments(t: np.ndarray, gap_s: float) -> list[slice]:
    """Stretches of consecutive perceived frames with no pause longer than ``gap_s`` between them."""
    cuts = np.flatnonzero(np.diff(t) > gap_s + 1e-9) + 1
    bounds = np.r_[0, cuts, len(t)]
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def _object_speeds(fo: pd.DataFrame, demo_times: np.ndarray, params: KeyframeParams) -> tuple[pd.DataFrame, tuple | None]:
    """Speeds of one object's kept frames (sorted), and (frames, smoothed xyz) of its seen ones.

    Each stretch the camera saw it without a pause over ``unseen_gap_s`` is smoothed on its own,
    never across a pause: carried in the gripper, an object is hidden under the hand and is seen
    again only where it was put. Where it reappears at least ``min_displacement`` from where it
    was last seen, it moved unseen: the kept frames of the pause become rows (``seen`` false)
    moving at the displacement over the pause's duration, so the motion forms an OMU like any."""
    t = fo["time"].to_numpy(float)
    p = fo[list(AXES)].to_numpy(float)
    kept_fps = 1.0 / np.median(np.diff(t)) if len(t) > 1 else params.target_fps
    raw = np.zeros_like(p)
    if len(t) > 1:
        raw[1:] = np.diff(p, axis=0) / np.diff(t)[:, None]
        raw[0] = raw[1]  # frame 0 takes the first difference (raw speed only)
    ps, vs = p.copy(), np.zeros_like(p)
    for seg in _segments(t, params.unseen_gap_s):
        if seg.stop - seg.start >= 2:
            ps[seg] = np.column_stack([_smooth(t[seg], p[seg, k], params, kept_fps) for k in range(3)])
            vs[seg] = np.gradient(ps[seg], t[seg], axis=0)
    rows = [pd.DataFrame({"frame": fo["frame"].to_numpy(), "time": t, "speed_raw": np.linalg.norm(raw, axis=1),
                          "vx": vs[:, 0], "vy": vs[:, 1], "vz": vs[:, 2], "seen": True})]
    segs = _segments(t, params.unseen_gap_s)
    for before, after in zip(segs[:-1], segs[1:]):
        i, j = before.stop - 1, after.start
        step = ps[j] - ps[i]
        if np.linalg.norm(step) < params.min_displacement:
            continue
        inside = demo_times[(demo_times > t[i] + 1e-9) & (demo_times < t[j] - 1e-9)]
        v = step / (t[j] - t[i])
        frames = np.interp(inside, t, fo["frame"].to_numpy(float)).round().astype(int)
        rows.append(pd.DataFrame({"frame": frames, "time": inside, "speed_raw": float(np.linalg.norm(v)),
                                  "vx": v[0], "vy": v[1], "vz": v[2], "seen": False}))
    out = pd.concat(rows, ignore_index=True).sort_values("time", kind="stable").reset_index(drop=True)
    out["speed"] = np.linalg.norm(out[["vx", "vy", "vz"]].to_numpy(float), axis=1)
    out["moving"] = (out["speed"] > params.speed_threshold) | ~out["seen"]
    out["airborne"] = False
    smoothed = (fo["frame"].to_numpy(), ps) if len(t) > 1 else None
    return out, smoothed


def _runs(moving: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i0, i1] (inclusive) of consecutive True values."""
    idx = np.flatnonzero(moving)
    if len(idx) == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.r_[idx[0], idx[breaks + 1]]
    ends = np.r_[idx[breaks], idx[-1]]
    return list(zip(starts.tolist(), ends.tolist()))


def _candidates(so: pd.DataFrame, params: KeyframeParams) -> list[dict]:
    """Motion runs of one object in one demonstration that pass the noise filters."""
    so = so.sort_values("time")
    t = so["time"].to_numpy(float)
    speed = so["speed"].to_numpy(float)
    # hysteresis: stretches above rest_speed, bridged over gaps up to merge_gap_s, are one run
    # when one of their frames exceeds the threshold (a slow final set-down after a fast carry
    # still belongs to the manipulation)
    airborne = so["airborne"].to_numpy(bool)
    merged: list[list[int]] = []
    moving = so["moving"].to_numpy(bool)
    for i0, i1 in _runs((speed > params.rest_speed) | moving):
        # a pause of any length in mid-air is no rest: the object is still being carried
        if merged and (t[i0] - t[merged[-1][1]] <= params.merge_gap_s + 1e-9
                       or airborne[merged[-1][1] + 1:i0].all()):
            merged[-1][1] = i1
        else:
            merged.append([i0, i1])
    merged = [[i0, i1] for i0, i1 in merged if moving[i0:i1 + 1].any()]
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 0.0))
    v = so[["vx", "vy", "vz"]].to_numpy(float)
    out = []
    for i0, i1 in merged:
        if t[i1] - t[i0] < params.min_omu_s - 1e-9:
            continue
        sl = slice(i0, i1 + 1)
        displacement = float(np.linalg.norm((v[sl] * dt[sl, None]).sum(axis=0)))
        if displacement < params.min_displacement:
            continue
        out.append({"object_id": so["object_id"].iloc[0], "t_start": float(t[i0]), "t_end": float(t[i1]),
                    "travel": float((speed[sl] * dt[sl]).sum()), "displacement": displacement})
    return out


def find_omus(speeds: pd.DataFrame, params: KeyframeParams | None = None) -> pd.DataFrame:
    """Cluster motion frames over time into OMUs (schema ``Omus``), in time order per demo."""
    params = params or KeyframeParams()
    speeds = Speeds.validate(speeds)
    rows = []
    for demo, sd in speeds.groupby("demo", sort=True):
        cands = [c for _, so in sd.groupby("object_id", sort=True) for c in _candidates(so, params)]
        cands.sort(key=lambda c: -c["travel"])
        accepted: list[dict] = []
        for c in cands:
            length = max(c["t_end"] - c["t_start"], 1e-9)
            home = None
            for a in accepted:
                overlap = min(a["t_end"], c["t_end"]) - max(a["t_start"], c["t_start"])
                if overlap >= params.contained_fraction * length - 1e-9:
                    home = a
                    break
            if home is None:
                accepted.append(dict(c))
            else:  # moved along with a bigger manipulation: the key frame waits for it to settle
                home["t_start"] = min(home["t_start"], c["t_start"])
                home["t_end"] = max(home["t_end"], c["t_end"])
        # the key frame is a frame the camera delivered (an unseen stretch's rows are not)
        times = np.unique(sd.loc[sd["seen"].to_numpy(bool), "time"].to_numpy(float))
        accepted.sort(key=lambda a: a["t_start"])
        for k, a in enumerate(accepted):
            later = times[times > a["t_end"] + 1e-9]
            key_time = float(later[0]) if len(later) else float(times[-1])
            rows.append({"demo": demo, "omu": k, "source_id": a["object_id"], "t_start": a["t_start"],
                         "t_end": a["t_end"], "key_time": key_time})
    cols = list(Omus.to_schema().columns)
    return Omus.validate(pd.DataFrame(rows, columns=cols))


def keyframe_positions(frames: pd.DataFrame, omus: pd.DataFrame, params: KeyframeParams | None = None) -> pd.DataFrame:
    """Positions of all objects at each OMU's key frame (schema ``Keyframes``).

    Averages over ``n_average`` full-rate frames from the key frame on, stopping before the
    next OMU of the demonstration starts.
    """
    frames = Frames.validate(frames)
    params = adapted(frames, params)
    omus = Omus.validate(omus)
    rows = []
    for demo, od in omus.groupby("demo", sort=True):
        fd = frames[frames["demo"] == demo]
        frame_times = fd.drop_duplicates("frame").sort_values("frame")[["frame", "time"]]
        od = od.sort_values("omu")
        starts = od["t_start"].to_numpy(float)
        for j, omu in enumerate(od.itertuples(index=False)):
            # the key frame: the camera frame at key_time (the first kept frame after the OMU)
            k = int(np.argmin(np.abs(frame_times["time"].to_numpy() - omu.key_time)))
            key_frame, key_time = int(frame_times["frame"].iloc[k]), float(frame_times["time"].iloc[k])
            window = frame_times.iloc[k:k + params.n_average]
            if params.average_s is not None:
                window = window[window["time"] < key_time + params.average_s]
            if j + 1 < len(starts):
                window = window[window["time"] < starts[j + 1]]
            if window.empty:
                window = frame_times.iloc[k:k + 1]
            mean = _window_mean(fd, window, key_time)
            for obj, pos in mean.iterrows():
                rows.append({"demo": demo, "keyframe": int(omu.omu), "frame": key_frame, "time": key_time,
                             "object_id": obj, "x": pos["x"], "y": pos["y"], "z": pos["z"],
                             "is_source": obj == omu.source_id})
    cols = list(Keyframes.to_schema().columns)
    return Keyframes.validate(pd.DataFrame(rows, columns=cols))


def _window_mean(fd: pd.DataFrame, window: pd.DataFrame, key_time: float) -> pd.DataFrame:
    """Per object, its mean position over the window's frames; an object the camera did not
    perceive in them is where it was last perceived before the key frame, else first after."""
    sel = fd[fd["frame"].isin(window["frame"])]
    mean = sel.groupby("object_id", sort=True)[list(AXES)].mean()
    missing = sorted(set(fd["object_id"]) - set(mean.index))
    if not missing:
        return mean
    rest = fd[fd["object_id"].isin(missing)]
    before, after = rest[rest["time"] < key_time], rest[rest["time"] >= key_time]
    last = before.sort_values("frame").groupby("object_id").tail(1)
    first = after[~after["object_id"].isin(last["object_id"])].sort_values("frame").groupby("object_id").head(1)
    filled = pd.concat([last, first]).set_index("object_id")[list(AXES)]
    return pd.concat([mean, filled]).sort_index()


def estimate_noise(frames: pd.DataFrame, params: KeyframeParams | None = None) -> float:
    """The camera's position noise per axis (m), measured in the recording itself.

    Second differences ``p[i+1] - 2 p[i] + p[i-1]`` of consecutive full-rate frames of one
    object have sd ``sqrt(6) sigma`` when the object is still, and a carried object's smooth
    motion adds only its acceleration; the median absolute value over all objects, axes and
    frames (most objects are still most of the time) is therefore a robust estimate of
    ``0.6745 sqrt(6) sigma``.
    """
    frames = Frames.validate(frames)
    d2 = []
    for _, fo in frames.groupby(["demo", "object_id"], sort=False):
        p = fo.sort_values("frame")[list(AXES)].to_numpy(float)
        if len(p) >= 3:
            d2.append((p[2:] - 2 * p[1:-1] + p[:-2]).ravel())
    if not d2:
        return 0.0
    return float(np.median(np.abs(np.concatenate(d2))) / (0.6745 * np.sqrt(6.0)))


def extract_keyframes(frames: pd.DataFrame, params: KeyframeParams | None = None,
                      objects: pd.DataFrame | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Frames -> (OMUs, key frames): ``object_speeds``, ``find_omus``, ``keyframe_positions``.

    ``objects`` (their extents) lets a pause in mid-air not end a manipulation."""
    _, omus, keyframes = speeds_and_keyframes(frames, params, objects)
    return omus, keyframes


def speeds_and_keyframes(frames: pd.DataFrame, params: KeyframeParams | None = None,
                         objects: pd.DataFrame | None = None) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """``extract_keyframes`` with the speeds it found the OMUs in (schema ``Speeds``), for the figure."""
    frames = Frames.validate(frames)
    params = adapted(frames, params)
    speeds = object_speeds(frames, params, objects)
    omus = find_omus(speeds, params)
    return speeds, omus, keyframe_positions(frames, omus, params)

