"""FES rowing: the ergometer model on Hamner 2010 (thesis section 6.1) and its seat/handle observation.

This module touches OpenSim; the controllers never do. It knows the ergometer geometry, the pose of
Table 6.1, the muscle groups, the knee limits and how to read the seat, the handle and the motion
angle (eq 6.1-6.2) from an OpenSim state.

Frames: the ergometer base is welded to the ground tilted by the machine's inclination about +Z;
its +X runs along the rail towards the feet (the subject faces +X), +Y is up. The seat and the
handle slide along base +X, so both positions grow towards the feet: the seat is at its largest
in Catch (knees bent) and smallest in Handle Pull (legs straight).

Integrator accuracy: the Thelen fibre dynamics are stiff, so a loose accuracy makes the
error-controlled explicit integrator reject steps. Measured on a 5 s open-loop stroke: 1e-3 runs
0.12-0.15x real time, 1e-4 0.44-0.51x, 1e-5 0.56x, 1e-7 0.64x; use 1e-5 or tighter for rowing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources

import opensim as osim

from fessim.controllers.contract import RowingObservation

BASE_MODEL_FILE = "FullBodyModel_Hamner2010_v2_0.osim"

SEAT_COORDINATE = "seatToBase"
HANDLE_COORDINATE = "cylinderToBase"
CHAIN_MUSCLE = "chain"
EQUIPMENT_BODIES = ("ergometer_base", "seat", "handle")
ARM_PULL_ACTUATOR = "arm_pull"
CHAIN_EXCITATION = 0.1  # control the loop gives CHAIN_MUSCLE every step: always active (6.1.5)
CHAIN_OPTIMAL_FIBER_LENGTH_M = 1.01
CHAIN_TENDON_SLACK_LENGTH_M = 0.30

# Seat positions of eq 6.1 (thesis convention): where this geometry puts the knee stops, the
# seat at knee -115 deg (Catch) and -30 deg (Handle Pull). The thesis's model gave 0.29 and -0.07;
# with the Table 6.1 pose on Hamner 2010 the stops sit at 0.283 and -0.096 (0.379 m apart).
CATCH_SEAT_POSITION_M = 0.283
HANDLE_PULL_SEAT_POSITION_M = -0.096


KNEE_EXTENSION_LIMIT_DEG = -30.0
KNEE_FLEXION_LIMIT_DEG = -115.0
SIDES = ("r", "l")
KNEE_COORDINATES = tuple(f"knee_angle_{side}" for side in SIDES)
# The arms have no muscles: these free coordinates get a passive damper each (ErgometerOptions).
DAMPED_ARM_COORDINATES = tuple(f"{name}_{side}" for side in SIDES
                               for name in ("arm_flex", "arm_add", "elbow_flex", "wrist_flex"))

PRO_SUP_RANGE_MAX_DEG = 180.0
RAIL_HEIGHT_M = 0.40  # base origin above the floor: only where the model is drawn
PELVIS_ABOVE_SEAT_M = 0.10
SEAT_MASS_KG = 2.0
HANDLE_MASS_KG = 0.5
SMALL_BODY_INERTIA_KG_M2 = 1e-3

# Table 6.1: initial value (degrees, or metres for the two sliders) and whether it is locked.
TABLE_6_1_POSE: dict[str, tuple[float, bool]] = {
    **{f"{name}_{side}": entry for side in SIDES for name, entry in {
        "hip_flexion": (114.218, False),
        "hip_adduction": (-0.548, False),
        "hip_rotation": (1.551, False),
        "knee_angle": (-113.461, False),
        "ankle_angle": (31.619, False),
        "subtalar_angle": (7.857, False),
        "mtp_angle": (0.000, True),
        "arm_flex": (50.631, False),
        "arm_add": (-0.684, False),
        "arm_rot": (-2.459, True),
        "elbow_flex": (27.330, False),
        "pro_sup": (180.000, True),
        "wrist_flex": (-6.156, False),
        "wrist_dev": (-0.129, True),
    }.items()},
    "lumbar_extension": (0.000, True),
    "lumbar_bending": (0.000, True),
    "lumbar_rotation": (0.000, True),
    SEAT_COORDINATE: (0.272, False),
    HANDLE_COORDINATE: (0.226, False),
}
TRANSLATIONS = {SEAT_COORDINATE, HANDLE_COORDINATE}

# Muscle groups of DESIGN.md: the same signal drives both legs.
GROUP_MUSCLES: dict[str, tuple[str, ...]] = {
    "Q": ("rect_fem", "vas_int"),
    "H": ("bifemlh", "bifemsh"),
}
ALL_GROUPS = ("Q", "H")


def group_muscles(group: str) -> tuple[str, ...]:
    """OpenSim muscle names of group 'Q' or 'H', both legs."""
    return tuple(f"{name}_{side}" for side in SIDES for name in GROUP_MUSCLES[group])


LEG_MUSCLES = tuple(m for g in ALL_GROUPS for m in group_muscles(g))


def base_model_path() -> str:
    """Path of the packaged Hamner 2010 full-body model."""
    return str(resources.files("fessim.exercises.data").joinpath(BASE_MODEL_FILE))


@dataclass(frozen=True)
class ErgometerOptions:
    """How to build the rowing ergometer model.

    inclination_deg: tilt of the rail about +Z; positive raises the foot end (seat rolls back).
    hand_inertia_factor: multiplies the hands' inertia so they do not spin in their point
        constraints (the thesis used 1000).
    chain_max_isometric_force_n: the chain muscle's maximum isometric force (OpenSim's default;
        the thesis gives none).
    chain_fiber_stretch_at_pose: chain fibre length over its optimal length at the Table 6.1
        pose; sets where the chain is anchored on the base, ahead of the handle. 0.6 keeps the
        fibre within 0.6-1.3 optimal lengths over a stroke: the chain pulls 40-130 N.
    max_arm_pull_force_n: upper bound of the arm pull actuator's control (N).
    knee_limit_stiffness_n_m_per_deg, knee_limit_damping_n_m_s_per_deg, knee_limit_transition_deg:
        the CoordinateLimitForce beyond -30 deg and -115 deg, in OpenSim's degree-based units
        (the thesis gives none); the defaults stop a 0.8 m/s seat within about 2 deg of the
        limit, rebounding about 1 mm off the -30 deg stop and 3 cm off the -115 deg stop.
    arm_damping_n_m_s_per_rad: viscous damping on each free arm coordinate (shoulder flexion and
        adduction, elbow, wrist flexion); 0 leaves the muscle-less arms swinging undamped.
    """

    inclination_deg: float = 1.0
    hand_inertia_factor: float = 1000.0
    chain_max_isometric_force_n: float = 1000.0
    chain_fiber_stretch_at_pose: float = 0.6
    max_arm_pull_force_n: float = 1000.0
    knee_limit_stiffness_n_m_per_deg: float = 100.0
    knee_limit_damping_n_m_s_per_deg: float = 4.0
    knee_limit_transition_deg: float = 2.0
    arm_damping_n_m_s_per_rad: float = 1.0


def _vec(values) -> osim.Vec3:
    return osim.Vec3(*values)


def _xyz(v: osim.Vec3) -> tuple[float, float, float]:
    return (v.get(0), v.get(1), v.get(2))


def _keep_only_leg_muscles(model: osim.Model) -> None:
    """Remove (not disable) every force but the FES-driven leg muscles."""
    forces = model.updForceSet()
    for i in reversed(range(forces.getSize())):
        if forces.get(i).getName() not in LEG_MUSCLES:
            forces.remove(i)


def _apply_pose(model: osim.Model) -> None:
    coordinates = model.updCoordinateSet()
    for side in SIDES:
        coordinates.get(f"pro_sup_{side}").setRangeMax(math.radians(PRO_SUP_RANGE_MAX_DEG))
    for name, (value, locked) in TABLE_6_1_POSE.items():
        if name in TRANSLATIONS:
            continue
        coordinate = coordinates.get(name)
        coordinate.setDefaultValue(math.radians(value))
        coordinate.setDefaultLocked(locked)


def _read_pose_geometry(model: osim.Model) -> tuple[dict, dict]:
    """Feet (calcn transforms) and grip points (hand mass centres) in the pelvis frame at the pose.

    Read before any ergometer part is added: adding a component invalidates the system.
    """
    state = model.initSystem()
    model.realizePosition(state)
    bodies = model.getBodySet()
    pelvis = bodies.get("pelvis")
    feet, grips = {}, {}
    for side in SIDES:
        feet[side] = bodies.get(f"calcn_{side}").findTransformBetween(state, pelvis)
        hand = bodies.get(f"hand_{side}")
        grips[side] = _xyz(hand.findStationLocationInAnotherFrame(state, hand.getMassCenter(), pelvis))
    return feet, grips


def _add_body(model, name: str, mass_kg: float):
    inertia = osim.Inertia(SMALL_BODY_INERTIA_KG_M2, SMALL_BODY_INERTIA_KG_M2, SMALL_BODY_INERTIA_KG_M2)
    body = osim.Body(name, mass_kg, osim.Vec3(0), inertia)
    model.addBody(body)
    return body


def _add_slider(model, name: str, base, location_in_base_m, child, range_m: tuple[float, float]):
    """SliderJoint along base +X whose coordinate carries the joint's name and Table 6.1 value."""
    joint = osim.SliderJoint(name, base, _vec(location_in_base_m), osim.Vec3(0), child,
                             osim.Vec3(0), osim.Vec3(0))
    coordinate = joint.updCoordinate()
    coordinate.setName(name)
    coordinate.setDefaultValue(TABLE_6_1_POSE[name][0])
    coordinate.setRangeMin(range_m[0])
    coordinate.setRangeMax(range_m[1])
    model.addJoint(joint)


def _scale_hand_inertia(model: osim.Model, factor: float) -> None:
    for side in SIDES:
        hand = model.updBodySet().get(f"hand_{side}")
        moments = hand.getInertia().getMoments()
        products = hand.getInertia().getProducts()
        hand.setInertia(osim.Inertia(*(factor * m for m in _xyz(moments)),
                                     *(factor * p for p in _xyz(products))))


def build_ergometer(options: ErgometerOptions = ErgometerOptions()) -> osim.Model:
    """Build the FES rowing model of section 6.1: Hamner 2010 on a rowing ergometer.

    Base welded to the ground at the inclination; seat on a slider (seatToBase) with the pelvis
    welded on it; handle on a slider (cylinderToBase); calcn welded to the base and hand mass
    centres point-constrained to the handle, where the Table 6.1 pose puts them; the chain as a
    Thelen2003Muscle from the handle to the base; a PointActuator pulling the handle back along
    the rail (control = newtons); CoordinateLimitForce on both knees; a viscous damper on each
    free arm coordinate. Only the eight FES leg muscles stay. Returns the model with its
    connections finalised, not initialised.
    """
    model = osim.Model(base_model_path())
    model.setName("fessim_rowing_ergometer")
    _keep_only_leg_muscles(model)
    _apply_pose(model)
    feet, grips = _read_pose_geometry(model)

    seat_at_pose_m = TABLE_6_1_POSE[SEAT_COORDINATE][0]
    handle_at_pose_m = TABLE_6_1_POSE[HANDLE_COORDINATE][0]
    # Pelvis origin in the base frame at the pose: the pelvis is welded upright on the seat.
    pelvis_in_base = (seat_at_pose_m, PELVIS_ABOVE_SEAT_M, 0.0)

    joints = model.updJointSet()
    joints.remove(joints.getIndex("ground_pelvis"))
    base = _add_body(model, "ergometer_base", 1.0)
    model.addJoint(osim.WeldJoint("baseToGround", model.getGround(), osim.Vec3(0, RAIL_HEIGHT_M, 0),
                                  osim.Vec3(0, 0, math.radians(options.inclination_deg)),
                                  base, osim.Vec3(0), osim.Vec3(0)))
    seat = _add_body(model, "seat", SEAT_MASS_KG)
    _add_slider(model, SEAT_COORDINATE, base, (0, 0, 0), seat, (-1.0, 1.0))
    pelvis = model.getBodySet().get("pelvis")
    model.addJoint(osim.WeldJoint("pelvisToSeat", seat, osim.Vec3(0, PELVIS_ABOVE_SEAT_M, 0), osim.Vec3(0),
                                  pelvis, osim.Vec3(0), osim.Vec3(0)))

    grip_mid_in_base = [pelvis_in_base[i] + (grips["r"][i] + grips["l"][i]) / 2 for i in range(3)]
    handle = _add_body(model, "handle", HANDLE_MASS_KG)
    _add_slider(model, HANDLE_COORDINATE, base,
                (grip_mid_in_base[0] - handle_at_pose_m, grip_mid_in_base[1], 0.0), handle, (-2.0, 2.0))

    for side in SIDES:
        foot = feet[side]
        foot_in_base = _vec(pelvis_in_base[i] + foot.p().get(i) for i in range(3))
        weld = osim.WeldConstraint(f"foot_{side}_on_base", base, foot_in_base,
                                   foot.R().convertRotationToBodyFixedXYZ(),
                                   model.getBodySet().get(f"calcn_{side}"), osim.Vec3(0), osim.Vec3(0))
        model.addConstraint(weld)
        hand = model.getBodySet().get(f"hand_{side}")
        grip_in_handle = _vec(pelvis_in_base[i] + grips[side][i] - grip_mid_in_base[i] for i in range(3))
        point = osim.PointConstraint(handle, grip_in_handle, hand, hand.getMassCenter())
        point.setName(f"hand_{side}_on_handle")
        model.addConstraint(point)
    _scale_hand_inertia(model, options.hand_inertia_factor)

    chain = osim.Thelen2003Muscle(CHAIN_MUSCLE, options.chain_max_isometric_force_n,
                                  CHAIN_OPTIMAL_FIBER_LENGTH_M, CHAIN_TENDON_SLACK_LENGTH_M, 0.0)
    chain_length_at_pose_m = (CHAIN_TENDON_SLACK_LENGTH_M
                              + options.chain_fiber_stretch_at_pose * CHAIN_OPTIMAL_FIBER_LENGTH_M)
    chain.addNewPathPoint("chain_on_handle", handle, osim.Vec3(0))
    chain.addNewPathPoint("chain_on_base", base, osim.Vec3(grip_mid_in_base[0] + chain_length_at_pose_m,
                                                           grip_mid_in_base[1], 0.0))
    chain.setDefaultActivation(CHAIN_EXCITATION)
    model.addForce(chain)

    arm_pull = osim.PointActuator("handle")
    arm_pull.setName(ARM_PULL_ACTUATOR)
    arm_pull.set_point(osim.Vec3(0))
    arm_pull.set_direction(osim.Vec3(-1, 0, 0))  # in the handle frame: back along the rail
    arm_pull.setOptimalForce(1.0)
    arm_pull.setMinControl(0.0)
    arm_pull.setMaxControl(options.max_arm_pull_force_n)
    model.addForce(arm_pull)

    for coordinate in KNEE_COORDINATES:
        limit = osim.CoordinateLimitForce(
            coordinate, KNEE_EXTENSION_LIMIT_DEG, options.knee_limit_stiffness_n_m_per_deg,
            KNEE_FLEXION_LIMIT_DEG, options.knee_limit_stiffness_n_m_per_deg,
            options.knee_limit_damping_n_m_s_per_deg, options.knee_limit_transition_deg)
        model.addForce(limit)

    if options.arm_damping_n_m_s_per_rad > 0:
        for coordinate in DAMPED_ARM_COORDINATES:
            damper = osim.SpringGeneralizedForce(coordinate)
            damper.setName(f"{coordinate}_damping")
            damper.setStiffness(0.0)
            damper.setViscosity(options.arm_damping_n_m_s_per_rad)
            model.addForce(damper)

    model.finalizeConnections()
    return model


def motion_angle_rad(seat_position_m: float, seat_velocity_m_s: float) -> float:
    """Motion angle of eq 6.1-6.2 in [0, 2 pi): 0 at Catch, pi at Handle Pull, pi/2 mid-drive."""
    s_c, s_hp = CATCH_SEAT_POSITION_M, HANDLE_PULL_SEAT_POSITION_M
    s_n = (seat_position_m - s_hp) / (s_c - s_hp) - (s_c - seat_position_m) / (s_c - s_hp)  # eq 6.1
    angle_rad = math.atan2(-seat_velocity_m_s, s_n) % (2 * math.pi)
    return 0.0 if angle_rad == 2 * math.pi else angle_rad  # -1e-17 % 2 pi rounds to 2 pi


def observe(model: osim.Model, state: osim.State) -> RowingObservation:
    """Seat and handle along the rail (the slider coordinates are already in the thesis
    convention) and the motion angle."""
    coordinates = model.getCoordinateSet()
    seat = coordinates.get(SEAT_COORDINATE)
    handle = coordinates.get(HANDLE_COORDINATE)
    seat_position_m = seat.getValue(state)
    seat_velocity_m_s = seat.getSpeedValue(state)
    return RowingObservation(
        time_s=state.getTime(),
        seat_position_m=seat_position_m,
        seat_velocity_m_s=seat_velocity_m_s,
        handle_position_m=handle.getValue(state),
        handle_velocity_m_s=handle.getSpeedValue(state),
        motion_angle_rad=motion_angle_rad(seat_position_m, seat_velocity_m_s),
    )


def constraint_gap_m(model: osim.Model, state: osim.State) -> float:
    """Worst violation of the feet welds and hand point constraints (m).

    A weld's violation is the larger of its origin gap and the gap at a point 0.2 m ahead
    along the foot, so a twist counts as well as a slide.
    """
    model.realizePosition(state)
    constraints = model.getConstraintSet()
    gap_m = 0.0
    for i in range(constraints.getSize()):
        constraint = constraints.get(i)
        weld = osim.WeldConstraint.safeDownCast(constraint)
        if weld is not None:
            frame_1, frame_2 = weld.getFrame1(), weld.getFrame2()
            for station in (osim.Vec3(0), osim.Vec3(0.2, 0, 0)):
                on_2 = frame_2.findStationLocationInAnotherFrame(state, station, frame_1)
                gap_m = max(gap_m, math.dist(_xyz(on_2), _xyz(station)))
            continue
        point = osim.PointConstraint.safeDownCast(constraint)
        body_1 = osim.PhysicalFrame.safeDownCast(point.getConnectee("body_1"))
        body_2 = osim.PhysicalFrame.safeDownCast(point.getConnectee("body_2"))
        on_1 = body_1.findStationLocationInGround(state, point.get_location_body_1())
        on_2 = body_2.findStationLocationInGround(state, point.get_location_body_2())
        gap_m = max(gap_m, math.dist(_xyz(on_1), _xyz(on_2)))
    return gap_m


def knee_limit_moments(model: osim.Model, state: osim.State) -> dict[str, float]:
    """Generalized force of each knee's CoordinateLimitForce (N m), by knee coordinate name:
    positive pushes the knee towards extension (out of the -115 deg stop), negative towards
    flexion (out of the -30 deg stop)."""
    model.realizeVelocity(state)
    forces = model.getForceSet()
    return {coordinate: osim.CoordinateLimitForce.safeDownCast(
                forces.get(f"{coordinate}_LimitForce")).calcLimitForce(state)
            for coordinate in KNEE_COORDINATES}
