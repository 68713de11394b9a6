"""A participant's own model on the tricycle: check it, fit the seat to it, solve its starting pose.

A model from OpenSim's Scale Tool keeps gait10dof18musc's names, not its lengths. The thesis fitted
its 1.70 m and 1.90 m models by hand (Tables 5.5, 5.6): it moved the seat and re-guessed the joints.
Here the seat (pelvis_tx) slides along its rail until the farthest pedal bends the knee as much as
Table 5.1 bends the base model's (the shorter leg decides); then each leg's knee and hip are solved
so that its foot is on its pedal at Table 5.1's crank angle, and OpenSim's assembly closes the rest.
The geometry is sagittal: gait10dof18musc's pelvis tilt, hips, knees and the crank all turn about Z.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import opensim as osim

from fessim.exercises import cycling
from fessim.exercises.machines import MUSCLE_NAMES
from fessim.exercises.subjects import SubjectError

SIDES = {"r": 1.0, "l": -1.0}  # side: sign of its pedal's arm on the crank
REQUIRED = {
    "coordinate": tuple(name for name in cycling.TABLE_5_1_POSE if name != cycling.CRANK_COORDINATE),
    "muscle": tuple(f"{name}_{side}" for side in SIDES for name in MUSCLE_NAMES),
    "body": tuple(f"{name}_{side}" for side in SIDES for name in ("femur", "calcn")),
}
SEAT_COORDINATE = "pelvis_tx"
KNEE_SAMPLES = 200  # over the knee's range, to find where the leg reaches farthest
BISECTION_STEPS = 60


def load_subject_model(path: str) -> osim.Model:
    """The model file read by OpenSim; SubjectError names the first required name it lacks."""
    name = Path(path).name
    try:
        model = osim.Model(path)
    except RuntimeError as error:
        reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise SubjectError(f"OpenSim cannot read {name}: {reason}", field="subject.model") from None
    present = {"coordinate": model.getCoordinateSet(), "muscle": model.getMuscles(), "body": model.getBodySet()}
    for kind, names in REQUIRED.items():
        lacking = [n for n in names if not present[kind].contains(n)]
        if lacking:
            more = f" (and {len(lacking) - 1} more: {', '.join(lacking[1:])})" if len(lacking) > 1 else ""
            raise SubjectError(f"{name} lacks {kind} {lacking[0]}{more}; a subject model needs "
                               f"gait10dof18musc's coordinates and muscles", field="subject.model")
    return model


@lru_cache(maxsize=16)
def subject_mass_kg(path: str) -> float:
    """Total body mass of a subject model file (kg)."""
    bodies = osim.Model(path).getBodySet()
    return sum(bodies.get(i).getMass() for i in range(bodies.getSize()))


class SeatedLegs:
    """A rider model's legs on the seat of Table 5.1 (pelvis, lumbar and ankles as it locks them).

    reach_m(side, knee_rad): distance in the sagittal plane from the hip centre (the femur's
    origin) to the pedal point on the foot; it grows as the knee straightens, up to `farthest`.
    """

    def __init__(self, model: osim.Model):
        self.model = model
        self.state = model.initSystem()
        self.coordinates = model.getCoordinateSet()
        for name, (value, _) in cycling.TABLE_5_1_POSE.items():
            if name != cycling.CRANK_COORDINATE:
                self._set(name, value if name in cycling.TRANSLATIONS else math.radians(value))
        self.foot_point = osim.Vec3(*cycling.FOOT_SUPPORT_ON_CALCN_M)
        self.farthest = {side: self._farthest(side) for side in SIDES}  # (knee rad, reach m)

    def _set(self, name: str, value: float) -> None:
        coordinate = self.coordinates.get(name)
        coordinate.setLocked(self.state, False)  # a model may lock what the seat sets (in this state only)
        coordinate.setValue(self.state, value, False)
        self.model.realizePosition(self.state)

    def _bodies(self, side: str):
        bodies = self.model.getBodySet()
        return bodies.get(f"femur_{side}"), bodies.get(f"calcn_{side}")

    def reach_m(self, side: str, knee_rad: float) -> float:
        self._set(f"knee_angle_{side}", knee_rad)
        femur, calcn = self._bodies(side)
        p = calcn.findStationLocationInAnotherFrame(self.state, self.foot_point, femur)
        return math.hypot(p.get(0), p.get(1))

    def _farthest(self, side: str) -> tuple[float, float]:
        knee = self.coordinates.get(f"knee_angle_{side}")
        low, high = knee.getRangeMin(), knee.getRangeMax()
        knees = [low + (high - low) * i / (KNEE_SAMPLES - 1) for i in range(KNEE_SAMPLES)]
        return max(((k, self.reach_m(side, k)) for k in knees), key=lambda pair: pair[1])

    def knee_for_reach_rad(self, side: str, reach_m: float) -> float:
        """The knee angle (rad) at which the leg reaches reach_m, bent no further than its range."""
        low = self.coordinates.get(f"knee_angle_{side}").getRangeMin()
        high = self.farthest[side][0]
        if self.reach_m(side, low) >= reach_m:
            return low
        for _ in range(BISECTION_STEPS):  # reach grows with the knee between low and high
            middle = (low + high) / 2
            low, high = (middle, high) if self.reach_m(side, middle) < reach_m else (low, middle)
        return (low + high) / 2

    def hip_xy_m(self, side: str, seat_m: float) -> tuple[float, float]:
        """The hip centre in the ground's sagittal plane with the seat at seat_m (pelvis_tx)."""
        self._set(SEAT_COORDINATE, seat_m)
        p = self._bodies(side)[0].getPositionInGround(self.state)
        return p.get(0), p.get(1)

    def seat_at_distance_m(self, side: str, distance_m: float) -> float:
        """The seat position (m) that puts the hip this far from the crank axle, behind it."""
        h0, h1 = self.hip_xy_m(side, 0.0), self.hip_xy_m(side, 1.0)
        e = (h1[0] - h0[0], h1[1] - h0[1])  # the hip moves linearly with the seat
        a = e[0] ** 2 + e[1] ** 2
        b = 2 * (h0[0] * e[0] + h0[1] * e[1])
        c = h0[0] ** 2 + h0[1] ** 2 - distance_m ** 2
        discriminant = b * b - 4 * a * c
        if discriminant < 0:  # the rail passes farther from the axle: its nearest point
            return -b / (2 * a)
        return (-b - math.sqrt(discriminant)) / (2 * a)

    def hip_for_point_rad(self, side: str, knee_rad: float, point_xy: tuple[float, float],
                          seat_m: float) -> float:
        """The hip flexion (rad) that turns the leg, knee at knee_rad, onto a point of the plane."""
        hip = self.hip_xy_m(side, seat_m)
        self._set(f"hip_flexion_{side}", 0.0)
        self._set(f"knee_angle_{side}", knee_rad)
        foot = self._bodies(side)[1].findStationLocationInGround(self.state, self.foot_point)
        turn = (math.atan2(point_xy[1] - hip[1], point_xy[0] - hip[0])
                - math.atan2(foot.get(1) - hip[1], foot.get(0) - hip[0]))
        return math.remainder(turn, 2 * math.pi)


@lru_cache(maxsize=1)
def table_5_1_far_knee_rad() -> float:
    """The base model's right knee angle (rad) with its pedal at the farthest, on Table 5.1's seat."""
    legs = SeatedLegs(osim.Model(cycling.base_model_path()))
    hip = legs.hip_xy_m("r", cycling.TABLE_5_1_POSE[SEAT_COORDINATE][0])
    return legs.knee_for_reach_rad("r", math.hypot(*hip) + cycling.CRANK_ARM_LENGTH_M)


def spindle_xy_m(sign: float, crank_rad: float) -> tuple[float, float]:
    """A pedal spindle in the ground's sagittal plane at a crank pin coordinate (rad)."""
    arm_m = sign * cycling.CRANK_ARM_LENGTH_M
    return -arm_m * math.sin(crank_rad), arm_m * math.cos(crank_rad)


def fitted_subject(path: str) -> tuple[osim.Model, dict[str, float]]:
    """A subject model file and its initial pose on the tricycle (deg, m), for build_tricycle.

    SubjectError when the model lacks a required name or its legs cannot reach the pedals from
    the seat's nearest position.
    """
    model = load_subject_model(path)
    legs = SeatedLegs(model)
    arm_m = cycling.CRANK_ARM_LENGTH_M
    far_knee_rad = table_5_1_far_knee_rad()
    wanted_m = max(legs.seat_at_distance_m(side, legs.reach_m(side, far_knee_rad) - arm_m) for side in SIDES)
    low_m, high_m = cycling.seat_rail_m(SEAT_COORDINATE)
    seat_m = min(max(wanted_m, low_m), high_m)
    for side in SIDES:
        gap_m = math.hypot(*legs.hip_xy_m(side, seat_m)) + arm_m - legs.farthest[side][1]
        if gap_m > 0:
            leg = "right" if side == "r" else "left"
            raise SubjectError(
                f"{Path(path).name} cannot reach the pedals: gap {gap_m * 100:.1f} cm between the {leg} "
                f"foot and its pedal at the farthest, with the leg straight and the seat at its nearest "
                f"(pelvis_tx {seat_m:.3f} m)", field="subject.model")

    pose = {name: value for name, (value, _) in cycling.TABLE_5_1_POSE.items()}
    pose[SEAT_COORDINATE] = seat_m
    crank_rad = math.radians(pose[cycling.CRANK_COORDINATE])
    for side, sign in SIDES.items():
        pedal = spindle_xy_m(sign, crank_rad)
        hip = legs.hip_xy_m(side, seat_m)
        knee_rad = legs.knee_for_reach_rad(side, math.hypot(pedal[0] - hip[0], pedal[1] - hip[1]))
        pose[f"knee_angle_{side}"] = math.degrees(knee_rad)
        pose[f"hip_flexion_{side}"] = math.degrees(legs.hip_for_point_rad(side, knee_rad, pedal, seat_m))
    return model, pose
