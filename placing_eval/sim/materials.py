# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Surface materials as the D435 sees them: colour, how often depth is missing, transparency.

The D435 matches the two infrared images; it loses depth where the scene gives it too little
texture or light back: dark, glossy and transparent surfaces (thesis 3.1.1, "Limitations": the
projector does not help on transparent plastic or dark surfaces; 4.1.4: the bottles' film is
hardly perceived). The numbers below are chosen to reproduce that behaviour qualitatively; there
is no published per-material figure.
"""

from __future__ import annotations

from dataclasses import dataclass

from placing_eval.sim.errors import SimConfigError

__all__ = ['Material', 'MATERIALS', 'material_index']


@dataclass(frozen=True)
class Material:
    """
    How one surface kind appears in the depth and colour streams.

    color: (r, g, b) 0..255 under frontal light; dropout: expected share [0, 1] of the
    surface's pixels without depth (in blobs, see noise.D435NoiseConfig.hole_sigma_px);
    noise_scale: factor on the depth RMS of the noise model [1].
    transparent: the ray may see this surface or what lies behind it; then returns is the share
    of pixels that measure this surface and passes the share that see through it (the rest is
    invalid).
    """

    name: str
    color: tuple
    dropout: float = 0.0
    noise_scale: float = 1.0
    transparent: bool = False
    returns: float = 0.0
    passes: float = 0.0

    def __post_init__(self) -> None:
        color = tuple(int(c) for c in self.color)
        if len(color) != 3 or min(color) < 0 or max(color) > 255:
            raise SimConfigError(f'material {self.name}: color must be three 0..255 values')
        object.__setattr__(self, 'color', color)
        for name in ('dropout', 'returns', 'passes'):
            value = float(getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise SimConfigError(f'material {self.name}: {name} must be in [0, 1]')
        if self.returns + self.passes > 1.0:
            raise SimConfigError(f'material {self.name}: returns + passes exceed 1')
        if not self.noise_scale > 0:
            raise SimConfigError(f'material {self.name}: noise_scale must be positive')


MATERIALS = {m.name: m for m in (
    # Grey plastic, little texture: some holes even with the projector.
    Material('container', (112, 118, 125), dropout=0.03),
    # Brown cardboard: matte and textured, the easy case.
    Material('cardboard', (186, 148, 102), dropout=0.01),
    Material('cardboard_dark', (150, 112, 75), dropout=0.01),
    # Dark red glossy plastic.
    Material('toolbox', (140, 28, 30), dropout=0.06),
    # Aluminium cans: specular, the pattern is lost in highlights.
    Material('aluminium', (196, 198, 204), dropout=0.08),
    # Film over the cans: thin and clear; mostly seen through, with glints.
    Material('can_film', (226, 228, 232), transparent=True, returns=0.05, passes=0.88,
             noise_scale=2.0),
    # PET water bottles: water and curved plastic scramble the pattern; nearly no depth.
    Material('pet', (170, 196, 214), transparent=True, returns=0.08, passes=0.04,
             noise_scale=3.0),
    # Film over the bottle packs.
    Material('bottle_film', (214, 222, 228), transparent=True, returns=0.12, passes=0.55,
             noise_scale=2.0),
    # Opaque blue bottle caps.
    Material('cap', (28, 78, 196), dropout=0.08),
    # Printed plastic bag of pet food, glossy in places.
    Material('pet_food_bag', (64, 140, 62), dropout=0.04),
    # Rubber ball and toy car.
    Material('ball', (222, 120, 22), dropout=0.02),
    Material('car_body', (204, 24, 32), dropout=0.03),
    # Black rubber tyres: dark, much depth lost.
    Material('tyre', (22, 22, 24), dropout=0.5),
)}


def material_index() -> dict:
    """Return {name: index} in a fixed order (index 0 is reserved for 'no hit')."""
    return {name: i + 1 for i, name in enumerate(sorted(MATERIALS))}
