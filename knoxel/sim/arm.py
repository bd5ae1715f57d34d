"""The Panda arm of the mobile manipulator: joints, IK, Cartesian hand lines, the grasp.

The joints are driven kinematically along minimum-jerk trajectories (``_apply`` sets their
states and the position motors hold them); Cartesian hand paths are solved with pybullet's
IK at ``SimParams.ik_hz`` and interpolated between. A grasp is a fixed constraint between the
hand and the object that forms and breaks by what the finger pads touch
(``knoxel.sim.gripper``); the object then moves only through the physics. Joints and links are
found by their URDF names (``PANDA_ARM_JOINTS``, ``TCP_LINK``), not by index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from knoxel.sim._quiet import pybullet as p  # not `import pybullet`: its banner would precede the CLI's one-line errors

from knoxel.sim.base import MIN_JERK_PEAK, BasePose, _min_jerk, _turn_xy, _wrap

PANDA_ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
TCP_LINK = "panda_grasptarget"  # between the finger pads
HOME = [0.0, -0.5, 0.0, -2.6, 0.0, 2.1, math.pi / 4]
# Posture for driving and after a put-down: the hand folded back high over the base, every link
# from the elbow on within 0.23 m ahead of the base centre and above 1.13 m, so clear of every
# desk (the base stands 0.25 m off) and of a five-level tower. At HOME the hand reaches 0.13 m
# over a desk edge at 0.97 m: it knocked towers down while the base turned, and when the hand
# collided again with the object it had just set down.
TUCK = [0.0, -1.2, 0.0, -2.6, 0.0, 1.6, math.pi / 4]
REST = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, math.pi / 4, 0.02, 0.02]
FINGER_OPEN = 0.04  # the Panda's widest finger opening, each finger from the centre (m)
# Farther than any point of the hand or of a held object lies from any arm joint or the base
# axis (the Panda reaches 0.86 m, the hand and a load add 0.3 m): a joint or base turn moves
# such a point by at most this times the angle.
LEVER = 1.5
# A hand line's IK step moves the hand at most ~1.2 cm (0.35 m/s at 30 Hz): a few hundredths of
# a radian per joint. A solution this far (rad) from its seed lies on another branch of the arm.
IK_JUMP = 0.3





@dataclass
class _Settle:
    """Watches an object after release: when it became still (and stayed still)."""

    obj: str
    since: float | None = None


class Arm:
    """Arm motion of a ``Robot`` (a mixin: the robot holds the state it uses)."""

    def _stow(self) -> None:
        """Fold the arm into the driving posture (``TUCK``)."""
        self._joint_move(TUCK)

    def tcp(self) -> np.ndarray:
        self.sync()
        return np.array(p.getLinkState(self.arm, self.tcp_link, computeForwardKinematics=True, physicsClientId=self.cid)[4])

    def _tcp_orn(self):
        self.sync()
        return p.getLinkState(self.arm, self.tcp_link, computeForwardKinematics=True, physicsClientId=self.cid)[5]

    def _apply(self, base: BasePose, q, finger: float, zero_velocity: bool = False) -> None:
        """Command the base pose, joints and fingers (with the velocities that lead there from the
        last command). While the physics rests (``knoxel.sim.rest``) nothing reads the robot's
        pybullet state, so it is written (and its velocities worked out) only when something
        does (``sync``)."""
        prev = getattr(self, "_last_base", None)
        last_q = getattr(self, "_last_q", None)
        fingers = self.gripper.fingers(finger)
        same_q = q is self.q  # a base drive or a pause passes the arm's own joints on
        targets = [*(self._last_q[:7] if same_q and last_q is not None else map(float, q)), *fingers]
        self._pending = (base, None if zero_velocity else prev, targets, None if zero_velocity else last_q)
        if not self.world.rest.skipping():
            self.sync()
        self._last_base = BasePose(base.x, base.y, base.yaw)
        self._last_q = targets
        # knoxel.sim.rest: a bound on how far the hand (and what it holds) moved
        turn = abs(_wrap(base.yaw - self.base.yaw))
        if not same_q:
            q = np.array(q, dtype=float)
            turn += float(np.abs(q - self.q).sum())
        self.travel += math.hypot(base.x - self.base.x, base.y - self.base.y) + LEVER * turn + 2 * (
            abs(fingers[0] - self._fingers[0]) + abs(fingers[1] - self._fingers[1]))
        self.base, self.q, self.finger, self._fingers = base, q, finger, fingers

    def sync(self) -> None:
        """Write the last commanded state into pybullet, if it is not there yet."""
        pending = getattr(self, "_pending", None)
        if pending is None:
            return
        self._pending = None
        base, prev, targets, last_q = pending
        cid, pr, dt = self.cid, self.params, self.world.dt
        orn = p.getQuaternionFromEuler([0, 0, base.yaw])
        p.resetBasePositionAndOrientation(self.arm, [base.x, base.y, pr.arm_mount_height], orn, physicsClientId=cid)
        p.resetBasePositionAndOrientation(self.base_body, [base.x, base.y, pr.arm_mount_height / 2], orn,
                                          physicsClientId=cid)
        if prev is not None:
            p.resetBaseVelocity(self.arm, [(base.x - prev.x) / dt, (base.y - prev.y) / dt, 0],
                                [0, 0, _wrap(base.yaw - prev.yaw) / dt], physicsClientId=cid)
        vels = [0.0] * len(targets) if last_q is None else [(a - b) / dt for a, b in zip(targets, last_q)]
        p.resetJointStatesMultiDof(self.arm, self.ik_joints, [[v] for v in targets], [[v] for v in vels],
                                   physicsClientId=cid)
        p.setJointMotorControlArray(self.arm, self.ik_joints, p.POSITION_CONTROL, targetPositions=targets,
                                    forces=[500.0] * 7 + [100.0, 100.0], physicsClientId=cid)
        self.gripper.carry_rider()

    def ride(self, on: bool) -> None:
        """Start or end an unsimulated carry of the held object (``knoxel.sim.rest``, RIDE): either
        way the load is first put where the hand holds it now."""
        g = self.gripper
        if on == g.riding or (on and g.held is None):
            return
        self.sync()  # riding, this puts the load where the hand is; not yet riding, only the hand
        g.riding = on
        if on:
            g.carry_rider()

    def _step(self, base: BasePose, q, finger: float) -> None:
        moved = (base.x, base.y, base.yaw) != (self.base.x, self.base.y, self.base.yaw) \
            or self.gripper.fingers(finger) != self._fingers \
            or (q is not self.q and bool((np.asarray(q, dtype=float) != self.q).any()))
        if moved or not self._still:
            # a still robot was set once with zero velocity; its position motors hold it
            self._apply(base, q, finger, zero_velocity=not moved)
        self._still = not moved
        self.world.step()
        g = self.gripper
        if g.riding:
            pass  # the load moves with the hand: what the pads touch is as it was when the ride began
        elif g.closing or g.held is not None:
            self.sync()  # the pads feel the state just simulated
            g.after_step(self.finger)
        elif g.stops != [None, None]:
            g.after_step(self.finger)  # fingers that stopped on something follow the command again: no touch read
        for w in self._watch:
            if self.world.is_still(w.obj):
                if w.since is None:
                    w.since = self.world.time
            else:
                w.since = None

    def _hold_still(self, seconds: float) -> None:
        for _ in range(int(round(seconds * self.params.physics_hz))):
            self._step(self.base, self.q, self.finger)

    def _ik(self, pos, orn, base: BasePose, q_seed, tol: float = 3e-4) -> np.ndarray:
        """Joint angles putting the TCP at ``pos`` (world) with orientation ``orn``; error-corrected."""
        cid = self.cid
        save_base = self.base
        orn_b = p.getQuaternionFromEuler([0, 0, base.yaw])
        p.resetBasePositionAndOrientation(self.arm, [base.x, base.y, self.params.arm_mount_height], orn_b,
                                          physicsClientId=cid)
        self._set_arm(q_seed)
        seed = np.asarray(q_seed, dtype=float)
        q = self._ik_solve(pos, orn, seed, REST, tol)
        # An empty hand may switch branch: held to the seed's branch, a hand that starts a line
        # turned away from the yaw asked for (after a tuck or a drive) never gets it back (the
        # position-only fallback keeps the seed's orientation all the way down), and closes
        # tilted and turned on the object (a cube gripped 0.7 rad off its faces, across its
        # edges, rolled 0.76 rad in the fingers and fell off the tower)
        if self.gripper.held is not None and float(np.abs(q - seed).max()) > IK_JUMP:
            # the null space pulled to REST onto another branch of the redundant arm: interpolating
            # to it swings the hand centimetres off its line (a held object was flung out of the
            # fingers); pull to the seed instead, which keeps the arm on its branch
            self._set_arm(seed)
            q = self._ik_solve(pos, orn, seed, list(seed) + list(REST[7:]), tol)
        if self.gripper.held is not None and float(np.abs(q - seed).max()) > IK_JUMP:
            # the orientation asked for is out of the wrist's range from here: keep the hand's
            # position on its line and let its orientation follow the seed's
            self._set_arm(seed)
            q = self._ik_solve(pos, None, seed, list(seed) + list(REST[7:]), tol)
        # restore the commanded state (the caller applies q on the next step)
        orn_s = p.getQuaternionFromEuler([0, 0, save_base.yaw])
        p.resetBasePositionAndOrientation(self.arm, [save_base.x, save_base.y, self.params.arm_mount_height], orn_s,
                                          physicsClientId=cid)
        self._set_arm(self.q)
        return q

    def _ik_solve(self, pos, orn, seed, rest, tol: float) -> np.ndarray:
        cid = self.cid
        target = np.asarray(pos, dtype=float)
        aim = target.copy()
        q = seed
        for _ in range(4):
            if orn is None:
                sol = p.calculateInverseKinematics(self.arm, self.tcp_link, aim.tolist(), lowerLimits=self._lower,
                                                   upperLimits=self._upper, jointRanges=self._ranges, restPoses=rest,
                                                   maxNumIterations=30, residualThreshold=1e-6, physicsClientId=cid)
            else:
                sol = p.calculateInverseKinematics(self.arm, self.tcp_link, aim.tolist(), orn, self._lower, self._upper,
                                                   self._ranges, rest, maxNumIterations=30, residualThreshold=1e-6,
                                                   physicsClientId=cid)
            q = np.array(sol[:7])
            self._set_arm(q)
            err = target - np.array(p.getLinkState(self.arm, self.tcp_link, computeForwardKinematics=True,
                                                   physicsClientId=cid)[4])
            if np.linalg.norm(err) < tol:
                break
            aim = aim + err
        return q

    def _set_arm(self, q) -> None:
        p.resetJointStatesMultiDof(self.arm, self.arm_joints, [[float(v)] for v in q], physicsClientId=self.cid)

    def _hand_line(self, goal, speed: float, finger: float | None = None,
                   on_progress: Callable[[float], bool] | None = None, turn: float = 0.0) -> bool:
        """Move the TCP along a straight line to ``goal`` with a min-jerk speed profile.

        ``turn`` (rad) turns the hand about the vertical through the TCP over the same profile, as
        a person turns an object in the hand while carrying it; a held object turns with it
        through the grasp constraint. ``on_progress(s)`` is called every step with the path
        fraction; returning True stops it. Returns False if stopped early.
        """
        pr = self.params
        start = self.tcp()
        goal = np.asarray(goal, dtype=float)
        yaw0 = self._hand_yaw
        dist = float(np.linalg.norm(goal - start))
        f0 = self.finger
        f1 = f0 if finger is None else finger
        # a correction under a millimetre (a lift to the carry height the hand is already at, but
        # for how far the load sags in the grasp) takes the steps its speed needs, not a whole
        # min_motion_time: at 0.1 mm the load's sag decided whether a carry began 0.25 s later
        duration = max(MIN_JERK_PEAK * dist / speed, MIN_JERK_PEAK * abs(turn) / pr.joint_speed,
                       pr.min_motion_time if dist > 1e-3 or abs(turn) > 1e-3 else 0.0,
                       pr.grip_time if f1 != f0 else 0.0)
        n = int(math.ceil(duration * pr.physics_hz))
        if n == 0:
            return True
        per_tick = max(1, int(round(pr.physics_hz / pr.ik_hz)))
        q_prev = self.q.copy()
        q_next, k_next = q_prev, 0
        done = True
        for k in range(1, n + 1):
            if k > k_next:
                k_prev, q_prev = k_next, q_next
                k_next = min(n, k_prev + per_tick)
                s = _min_jerk(k_next / n)
                self._hand_yaw = yaw0 + turn * s
                q_next = q_prev if dist < 1e-6 and turn == 0.0 else \
                    self._ik(start + (goal - start) * s, self._down_orn(), self.base, q_prev,
                             tol=2e-4 if k_next == n else 1.5e-3)
            a = (k - k_prev) / (k_next - k_prev)
            q = q_prev + (q_next - q_prev) * a
            self._step(self.base, q, f0 + (f1 - f0) * _min_jerk(k / n))
            if on_progress is not None and on_progress(_min_jerk(k / n)):
                done = False
                break
        if turn != 0.0 and self._grasp_offset is not None:
            # a believed grasp offset (TCP - object centre) turns with the hand about the TCP
            self._grasp_offset = _turn_xy(self._grasp_offset, self._hand_yaw - yaw0)
        return done

    def _joint_move(self, q_goal, finger: float | None = None) -> None:
        q0 = self.q.copy()
        q_goal = np.asarray(q_goal, dtype=float)
        f0 = self.finger
        f1 = f0 if finger is None else finger
        pr = self.params
        duration = max(MIN_JERK_PEAK * float(np.max(np.abs(q_goal - q0))) / pr.joint_speed, pr.min_joint_time)
        n = int(math.ceil(duration * self.params.physics_hz))
        for k in range(1, n + 1):
            s = _min_jerk(k / n)
            self._step(self.base, q0 + (q_goal - q0) * s, f0 + (f1 - f0) * s)

    def _down_orn(self):
        return p.getQuaternionFromEuler([math.pi, 0, self._hand_yaw])

    def _attach(self, width: float) -> str | None:
        """End a close: the object both pads touch is held (None: nothing between the fingers)."""
        self.sync()
        return self.gripper.grasp(width)

    def _release(self) -> float:
        self.ride(False)
        self.gripper.release()
        self._grasp_offset = None
        return self.world.time

    def open_hand(self, by: float | None = None) -> None:
        """Let go and open each finger by ``by`` (default ``SimParams.grip_loosen``) from where it stopped."""
        self.ride(False)
        self.gripper.open()
        self._grasp_offset = None
        self._loosen(self.params.grip_loosen if by is None else by)

    def _loosen(self, by: float) -> None:
        """Open each finger by ``by`` from where it stopped, over ``grip_time`` (the hand holds still)."""
        g = self.gripper
        start = list(self._fingers)
        self.finger = min(start)
        n = max(1, int(math.ceil(self.params.grip_time * self.params.physics_hz)))
        for k in range(1, n + 1):
            s = _min_jerk(k / n)
            g.stops = [f + by * s for f in start]
            self._step(self.base, self.q, self.finger)
