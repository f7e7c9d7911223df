"""Tone matching across a cycle that never changes an animal's coat.

A cycle cut from frames of unlike brightness (plates of different exposure, an animal
in shade) flickers when played; matching the frames' lightness (CIELAB L mean and
spread) to the cycle's removes that. It must never recolour an animal: a white horse
in a brown herd, a brown-and-white cow's face. So the match is of lightness only (a
and b, the hue and chroma, are never touched), and it is made only where the coats
are alike (``coats_alike``): every two frames' colour distributions are compared,
chroma (a*, b* at one lightness, which the light on an animal does not change) and
lightness apart, by a 1-D earth-mover's distance over quantiles. Where two coats
differ (chroma beyond ``COAT_CHROMA``, lightness beyond ``COAT_LIGHTNESS``), nothing is
matched: in one photo the animals share the light, so what differs that much between
them is their coats, and a lightness-only match would still turn a white animal grey.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import cv2
import numpy as np

if TYPE_CHECKING:
    from herdstudio.core.animate.sprite_set import Sprite

MATCH_TOLERANCE = 0.6
"""Frames whose mean lightness (L*, 0-100) is within this of the cycle's (and lightness
spread within 2%) are left untouched: matching only acts where the frames differ."""
COAT_CHROMA = 20.0
"""Largest earth-mover's distance (a* plus b*, at L* 50) between two frames' chroma for
the coats to count as alike. Measured: 4-13 within the COCO herds and 0 on the gallop,
16 between one synthetic animal lit at 0.55x and at 1.5x; a brown against a white coat
36."""
COAT_LIGHTNESS = 20.0
"""Largest earth-mover's distance (L*, 0-100) between two frames' lightness for the coats
to count as alike. Measured: 5-9 within the COCO herds, 13.8 between the gallop's
plates; a light grey against a white coat 26, a dark grey against a white 42."""
QUANTILES = np.linspace(0.025, 0.975, 39)
MAX_SAMPLES = 20_000


@dataclass(frozen=True, slots=True)
class Coat:
    """One frame's opaque colours.

    Attributes
    ----------
    quantiles : (3, q) float ndarray
        Quantiles of L*, and of a*, b* at L* 50 (``exposure_free``).
    mean : (3,) float ndarray
        The mean CIELAB (L* 0-100).
    lightness_std : float
        The standard deviation of L*.
    """

    quantiles: np.ndarray
    mean: np.ndarray
    lightness_std: float


def opaque_lab(rgba: np.ndarray) -> np.ndarray:
    """CIELAB (L* 0-100, a*, b*) of a sprite's opaque pixels (alpha > 127).

    Parameters
    ----------
    rgba : (H, W, 4) uint8 ndarray

    Returns
    -------
    (n, 3) float32 ndarray
    """
    opaque = rgba[..., 3] > 127
    rgb = np.ascontiguousarray(rgba[..., :3]).astype(np.float32) / 255.0
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)[opaque]


def coat_of(rgba: np.ndarray) -> Coat | None:
    """The frame's ``Coat``.

    Parameters
    ----------
    rgba : (H, W, 4) uint8 ndarray

    Returns
    -------
    Coat or None
        None for fewer than 4 opaque pixels.
    """
    lab = opaque_lab(rgba)
    if len(lab) < 4:
        return None
    sample = exposure_free(lab[:: max(1, len(lab) // MAX_SAMPLES)])
    return Coat(np.quantile(sample, QUANTILES, axis=0).T, lab.mean(axis=0), float(lab[:, 0].std()))


def exposure_free(lab: np.ndarray) -> np.ndarray:
    """``lab`` with a* and b* brought to L* 50.

    a* / (L* + 16) and b* / (L* + 16) do not change when the light on an animal does (XYZ
    scaled), so a coat keeps its values.

    Parameters
    ----------
    lab : (..., 3) float ndarray

    Returns
    -------
    (..., 3) float32 ndarray
        A copy.
    """
    out = np.array(lab, np.float32, copy=True)
    out[..., 1:] *= 66.0 / np.maximum(out[..., :1] + 16.0, 1.0)
    return out


def coat_distances(coats: Sequence[Coat]) -> tuple[float, float]:
    """The largest (chroma, lightness) earth-mover's distance between two of the coats.

    Per channel the 1-D distance is the mean absolute difference of the quantiles; the
    chroma distance adds a* and b* (at L* 50, ``exposure_free``).

    Parameters
    ----------
    coats : sequence of Coat

    Returns
    -------
    chroma, lightness : float
    """
    quantiles = np.stack([c.quantiles for c in coats])  # (n, 3, q)
    diff = np.abs(quantiles[:, None] - quantiles[None, :]).mean(axis=3)  # (n, n, 3)
    return float((diff[..., 1] + diff[..., 2]).max()), float(diff[..., 0].max())


def coats_alike(coats: Sequence[Coat]) -> bool:
    """True when no two frames' coats differ (``COAT_CHROMA``, ``COAT_LIGHTNESS``).

    Then a lightness match evens out the light; it does not recolour an animal.

    Parameters
    ----------
    coats : sequence of Coat

    Returns
    -------
    bool
    """
    chroma, lightness = coat_distances(coats)
    return chroma <= COAT_CHROMA and lightness <= COAT_LIGHTNESS


def match_cycle_colors(sprites: Sequence[Sprite], *, strength: float = 1.0) -> list[Sprite]:
    """Bring each sprite's lightness (L* mean and spread) to the cycle's where coats are alike.

    Hue and chroma are kept, and a herd of unlike coats is left as it is. Transparent pixels
    and frames already in tone (``MATCH_TOLERANCE``) are left alone.

    Parameters
    ----------
    sprites : sequence of Sprite
    strength : float
        In [0, 1]: blends between the original (0) and the full match (1).

    Returns
    -------
    list of Sprite
        New sprites where changed, the same objects elsewhere.
    """
    coats = [coat_of(sprite.rgba) for sprite in sprites]
    valid = [c for c in coats if c is not None]
    if not valid or not coats_alike(valid):
        return list(sprites)
    target_mean = float(np.mean([c.mean[0] for c in valid]))
    target_std = float(np.mean([c.lightness_std for c in valid]))
    out = []
    for sprite, coat in zip(sprites, coats, strict=True):
        if coat is None:
            out.append(sprite)
            continue
        mean, std = float(coat.mean[0]), coat.lightness_std
        gain = target_std / std if std > 1e-3 else 1.0
        if abs(mean - target_mean) < MATCH_TOLERANCE and abs(gain - 1.0) < 0.02:
            out.append(sprite)
            continue
        rgba = _lightness_matched(sprite.rgba, mean, gain, target_mean, strength)
        out.append(replace(sprite, rgba=rgba))
    return out


def _lightness_matched(
    rgba: np.ndarray, mean: float, gain: float, target: float, strength: float
) -> np.ndarray:
    """``rgba`` with its lightness L* moved to ``(L* - mean) * gain + target``; a* and b*
    kept (float CIELAB, so the round trip does not quantise the hue)."""
    rgb = np.ascontiguousarray(rgba[..., :3]).astype(np.float32) / 255.0
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)
    lightness = lab[..., 0]
    lab[..., 0] = np.clip(
        lightness + strength * ((lightness - mean) * gain + target - lightness), 0.0, 100.0
    )
    back = cv2.cvtColor(lab, cv2.COLOR_LAB2RGB)
    rgb = np.clip(np.round(back * 255.0), 0, 255).astype(np.uint8)
    rgb = np.where(rgba[..., 3:] > 0, rgb, rgba[..., :3])
    return np.dstack([rgb, rgba[..., 3]])


def color_change(before: np.ndarray, after: np.ndarray) -> tuple[float, float]:
    """How far ``after``'s opaque colours moved from ``before``'s.

    Parameters
    ----------
    before, after : (H, W, 4) uint8 ndarray
        A cut-out and its sprite.

    Returns
    -------
    mean : float
        CIELAB ΔE of the mean colours.
    histogram : float
        The per-channel earth-mover's distances of the histograms, combined as a ΔE.
        Both are 0 when either has fewer than 4 opaque pixels.
    """
    a, b = opaque_lab(before), opaque_lab(after)
    if len(a) < 4 or len(b) < 4:
        return 0.0, 0.0
    mean = float(np.linalg.norm(a.mean(axis=0) - b.mean(axis=0)))
    qa, qb = (np.quantile(x[:: max(1, len(x) // MAX_SAMPLES)], QUANTILES, axis=0) for x in (a, b))
    hist = float(np.linalg.norm(np.abs(qa - qb).mean(axis=0)))
    return mean, hist
