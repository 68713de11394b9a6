"""A run replayed through its model: where each drawn body's stations and each drawn muscle's path
points were at chosen instants, computed by OpenSim from the recorded states (`fessim animate`).

A body is drawn as segments from its origin to its stations: its offset frames, the joint centres
of the bodies it carries, the points its constraints hold (e.g. the tricycle's pedal spindles on
the crank) and, for a body with no other station, its mass centre. Every position is OpenSim's own
(findStationLocationInGround, the muscles' current paths), realised once per frame at the
position stage; between two recorded instants the states are interpolated linearly.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import opensim as osim

from fessim.sim.opensim_log import quiet_opensim
from fessim.sim.states_file import RecordedStates

quiet_opensim()  # no ./opensim.log; errors only (setting a locked coordinate's recorded value warns)
ORIGIN = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Station:
    """A point fixed on a body: its name, the body's, and where on it (m, in the body's frame)."""

    body: str
    location_m: tuple[float, float, float]


@dataclass(frozen=True)
class Replay:
    """The drawn geometry at each frame.

    time_s: (frames,) the frames' instants; stations: the drawn points, stations_m (frames,
    stations, 3) their places in ground (m); segments: (body, station index, station index) each, a
    body's origin to one of its stations; muscles: the drawn muscles, paths_m[frame][muscle] its
    path points in ground (m, (points, 3)).
    """

    time_s: np.ndarray
    stations: tuple[Station, ...]
    stations_m: np.ndarray
    segments: tuple[tuple[str, int, int], ...]
    muscles: tuple[str, ...]
    paths_m: list[list[np.ndarray]]

    def station_m(self, body: str, location_m: Sequence[float] = ORIGIN) -> np.ndarray:
        """(frames, 3): where that station of a body was at each frame (m)."""
        return self.stations_m[:, self.stations.index(Station(body, _key(location_m)))]


def _key(location_m) -> tuple[float, float, float]:
    return tuple(round(float(x), 9) for x in location_m)


def _vec(vec3) -> tuple[float, float, float]:
    return _key(vec3.get(i) for i in range(3))


def _on_base(frame) -> tuple[str, tuple[float, float, float]]:
    """(the body a frame is fixed on, the frame's origin on it, m)."""
    return frame.findBaseFrame().getName(), _vec(frame.findTransformInBaseFrame().p())


def body_segments(model: osim.Model, bodies: Sequence[str]) -> dict[str, list[Station]]:
    """{body: the stations its segments reach from its origin}: its offset frames, its joints' child
    frames on the bodies it carries (a joint that translates, as the knee's, moves the child's
    frame off the parent's), the points its constraints hold; the mass centre when none."""
    drawn = set(bodies)
    found = {body: [] for body in bodies}
    replaced = set()
    joints = model.getJointSet()
    for i in range(joints.getSize()):
        joint = joints.get(i)
        parent, location = _on_base(joint.getParentFrame())
        child, child_location = _on_base(joint.getChildFrame())
        if parent in drawn and child in drawn:
            found[parent].append(Station(child, child_location))
            replaced.add(joint.getParentFrame().getAbsolutePathString())
    for component in model.getComponentsList():
        frame = osim.PhysicalOffsetFrame.safeDownCast(component)
        if frame is not None and frame.getAbsolutePathString() not in replaced:
            body, location = _on_base(frame)
            if body in drawn:
                found[body].append(Station(body, location))
    constraints = model.getConstraintSet()
    for i in range(constraints.getSize()):
        constraint = constraints.get(i)
        on_line = osim.PointOnLineConstraint.safeDownCast(constraint)
        point = osim.PointConstraint.safeDownCast(constraint)
        if on_line is not None:
            held = [(on_line.getConnectee("line_body").getName(), on_line.get_point_on_line()),
                    (on_line.getConnectee("follower_body").getName(), on_line.get_point_on_follower())]
        elif point is not None:
            held = [(point.getConnectee("body_1").getName(), point.get_location_body_1()),
                    (point.getConnectee("body_2").getName(), point.get_location_body_2())]
        else:
            held = []
        for body, location in held:
            if body in drawn:
                found[body].append(Station(body, _vec(location)))
    for body, stations in found.items():
        unique = [s for s in dict.fromkeys(stations) if s != Station(body, ORIGIN)]
        found[body] = unique or [Station(body, _vec(model.getBodySet().get(body).getMassCenter()))]
    return found


def interpolated(states: RecordedStates, time_s: np.ndarray) -> np.ndarray:
    """(frames, state variables): the recorded states at each time, linear between two instants."""
    after = np.clip(np.searchsorted(states.time_s, time_s, side="right"), 1, len(states.time_s) - 1)
    if len(states.time_s) == 1:
        return np.repeat(states.values, len(time_s), axis=0)
    t0, t1 = states.time_s[after - 1], states.time_s[after]
    weight = np.clip((time_s - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0, 1.0)[:, None]
    return states.values[after - 1] * (1 - weight) + states.values[after] * weight


def _index(stations: list[Station], station: Station) -> int:
    """The station's index in the list, appended when new."""
    if station not in stations:
        stations.append(station)
    return stations.index(station)


def replay(model_path: Path, states: RecordedStates, time_s: np.ndarray, bodies: Sequence[str] | None,
           muscles: Sequence[str]) -> Replay:
    """Set the model to the recorded state at each time and read the drawn geometry of those bodies
    (None: every body with mass) and muscles.

    ValueError (one line) when the model lacks a body or muscle, or the states do not belong to it."""
    model = osim.Model(str(model_path))
    state = model.initSystem()
    names = [model.getStateVariableNames().get(i) for i in range(model.getNumStateVariables())]
    missing = [name for name in names if name not in states.labels]
    if missing:
        raise ValueError(f"the states file does not belong to the model: it lacks {missing[0]}")
    columns = [states.labels.index(name) for name in names]
    body_set, muscle_set = model.getBodySet(), model.getMuscles()
    if bodies is None:
        bodies = [body_set.get(i).getName() for i in range(body_set.getSize()) if body_set.get(i).getMass() > 0]
    unknown = [b for b in bodies if not body_set.contains(b)] + [m for m in muscles if not muscle_set.contains(m)]
    if unknown:
        raise ValueError(f"the model has no body or muscle named {unknown[0]!r}")
    stations, segments = [], []
    for body, reached in body_segments(model, bodies).items():
        origin = _index(stations, Station(body, ORIGIN))
        segments += [(body, origin, _index(stations, station)) for station in reached]
    placed = [(body_set.get(s.body), osim.Vec3(*s.location_m)) for s in stations]
    paths = [muscle_set.get(m).getGeometryPath() for m in muscles]
    stations_m = np.empty((len(time_s), len(stations), 3))
    paths_m = []
    for frame, values in enumerate(interpolated(states, np.asarray(time_s, float))[:, columns]):
        model.setStateVariableValues(state, osim.Vector(values.tolist()))
        model.realizePosition(state)
        for k, (body, location) in enumerate(placed):
            stations_m[frame, k] = body.findStationLocationInGround(state, location).to_numpy()
        frame_paths = []
        for path in paths:
            points = path.getCurrentPath(state)
            frame_paths.append(np.array([points.get(i).getLocationInGround(state).to_numpy()
                                         for i in range(points.getSize())]))
        paths_m.append(frame_paths)
    return Replay(np.asarray(time_s, float), tuple(stations), stations_m, tuple(segments), tuple(muscles), paths_m)

