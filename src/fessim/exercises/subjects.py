"""Subjects of other sizes: a base model scaled uniformly to a height and a mass (section 5.3.6).

The thesis scaled its models by hand, every segment by the same factor; OpenSim's Model.scale
does that here, scaling muscle lengths with their paths. Equipment is added afterwards, unscaled.
"""

from __future__ import annotations

import opensim as osim


class SubjectError(ValueError):
    """The subject cannot use the equipment (e.g. the feet cannot reach the pedals); field: the
    scenario field to name."""

    def __init__(self, message: str, field: str = "subject"):
        super().__init__(message)
        self.field = field


def default_mass_kg(height_m: float, base_height_m: float, base_mass_kg: float) -> float:
    """Mass at the base model's body-mass index: m = m_base (h / h_base)^2."""
    return base_mass_kg * (height_m / base_height_m) ** 2


def scale_model(model: osim.Model, factor: float, mass_kg: float) -> None:
    """Scale every body of a model (geometry, joints, muscle paths) by `factor`, total mass to mass_kg.

    Mass is redistributed in the base model's proportions.
    """
    state = model.initSystem()
    scales = osim.ScaleSet()
    bodies = model.getBodySet()
    for i in range(bodies.getSize()):
        scale = osim.Scale()
        scale.setSegmentName(bodies.get(i).getName())
        scale.setScaleFactors(osim.Vec3(factor))
        scale.setApply(True)
        scales.cloneAndAppend(scale)
    if not model.scale(state, scales, True, mass_kg):
        raise SubjectError(f"OpenSim could not scale the model by {factor:.3f}")
