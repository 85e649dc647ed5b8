"""Real structure cuts (the real side of Fig. 17): a grey image (a light-optical
micrograph or a CT slice) segmented into grain, bond and pore and measured as
`vitrify section` measures a model's cuts (`analysis.sections.section_statistics`).

Choices (docs/sections.md):
- Three phases by grey value, brightest grain, then bond, darkest pore: thresholds
  given, or multi-level Otsu (three classes) over the specimen.
- Specimen mask 'auto' as for CT volumes (`segment.specimen`: brighter than the air by
  Otsu, largest component, holes filled); the statistics are then taken in the largest
  axis-aligned square inside the specimen, so that the counting frame and the border
  rules of the model's sections apply unchanged.
- Touching grain sections are split by a watershed of the distance transform seeded at
  its h-maxima (h in pixels), as for CT volumes; a section too thin for an h-maximum
  is seeded at its deepest pixel."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..io.regions import REGION_BOND, REGION_GRAIN, REGION_PORE
from .sections import SectionImage, section_statistics


class ImageError(InputError):
    """An image that cannot be analysed (names the file or option and why)."""


@dataclass
class Analysis:
    thresholds: tuple[float, float]
    window: tuple[int, int, int, int]  # row0, row1, col0, col1 of the measured square
    image: SectionImage                # region and grain ids inside the window
    statistics: dict


def read_grey(path: str) -> np.ndarray:
    """An image's grey values at the image's own depth (``io.images.read_grey``)."""
    from ..io.images import read_grey as read

    return read(path, "image", ImageError)


def inner_square(mask: np.ndarray) -> tuple[int, int, int, int]:
    """The largest square (rows r0:r1, cols c0:c1) wholly inside the mask, centred on
    the mask's centroid (shrunk until it fits)."""
    rows, cols = np.nonzero(mask)
    cr, cc = rows.mean(), cols.mean()
    half = int(np.sqrt(mask.sum() / np.pi) / np.sqrt(2.0)) + 1  # inscribed in a disk of the mask's area
    while half > 0:
        r0, r1 = int(round(cr)) - half, int(round(cr)) + half
        c0, c1 = int(round(cc)) - half, int(round(cc)) + half
        if r0 >= 0 and c0 >= 0 and r1 <= mask.shape[0] and c1 <= mask.shape[1] and mask[r0:r1, c0:c1].all():
            return r0, r1, c0, c1
        half -= 1
    raise ImageError("specimen mask: no square fits inside the specimen")


def split_grains(grain: np.ndarray, h_pixels: float) -> np.ndarray:
    """Grain-section ids (-1 elsewhere) of a grain mask, touching sections split as
    for CT volumes (`segment.split_touching`)."""
    from scipy import ndimage

    from ..ct.segment import split_touching

    labels, n = ndimage.label(grain)
    if n == 0:
        return np.full(grain.shape, -1, np.int32)
    return split_touching(grain, labels, n, h_pixels)[0] - 1  # labels from 1; -1 outside grains


def specimen_of(grey: np.ndarray, specimen_mask: str) -> np.ndarray:
    """The specimen mask of an image (2D) or volume (3D): 'auto' as for CT volumes
    (`segment.specimen`), or 'none' (everything)."""
    from ..ct.segment import specimen

    if specimen_mask == "auto":
        mask = specimen(grey[None])[0] if grey.ndim == 2 else specimen(grey)
    elif specimen_mask == "none":
        mask = np.ones(grey.shape, bool)
    else:
        raise ImageError(f"--mask: must be 'auto' or 'none', got {specimen_mask!r}")
    if not mask.any():
        raise ImageError("specimen mask: empty (an image of one grey value?)")
    return mask


def phase_thresholds(values: np.ndarray, thresholds=None) -> tuple[float, float]:
    """(pore/bond, bond/grain) thresholds: given (checked), or multi-level Otsu with
    three classes over the specimen's grey values."""
    from skimage.filters import threshold_multiotsu

    if thresholds is not None:
        t1, t2 = (float(t) for t in thresholds)
        if not t1 < t2:
            raise ImageError(f"--thresholds: the pore/bond threshold must be below the bond/grain one, got {t1} {t2}")
        return t1, t2
    if len(np.unique(values)) < 3:
        raise ImageError("thresholds: fewer than three grey values in the specimen; give --thresholds")
    values = np.asarray(values)
    if values.dtype.kind in "ui" and int(values.max()) - int(values.min()) < 4096:
        t1, t2 = (float(t) for t in threshold_multiotsu(values, classes=3))  # one bin per grey value
    else:
        # 16-bit or float grey values: Otsu over 4096 bins (its search is quadratic in
        # the bins; one per value of a 16-bit image takes minutes).
        counts, edges = np.histogram(values, bins=4096)
        t1, t2 = (float(t) for t in threshold_multiotsu(hist=(counts, 0.5 * (edges[1:] + edges[:-1])), classes=3))
    return t1, t2


def phases(grey: np.ndarray, t1: float, t2: float) -> np.ndarray:
    """Region labels by grey value: grain above t2, bond above t1, pore at or below."""
    return np.where(grey > t2, REGION_GRAIN, np.where(grey > t1, REGION_BOND, REGION_PORE)).astype(np.uint8)


def checked_grey(grey, ndim: int, shape_rule: str, size: float, size_rule: str, error=ImageError) -> np.ndarray:
    """The grey values as an array, after checking the pixel (voxel) size is positive
    and the array has ``ndim`` dimensions; ``error`` carries the rule broken."""
    if not size > 0:
        raise error(f"{size_rule}, got {size}")
    grey = np.asarray(grey)
    if grey.ndim != ndim:
        raise error(f"{shape_rule}, got shape {grey.shape}")
    return grey


def analyze(grey: np.ndarray, pixel_um: float, thresholds: tuple[float, float] | None = None,
            specimen_mask: str = "auto", h_pixels: float = 2.0, min_area_um2: float = 0.0) -> Analysis:
    grey = checked_grey(grey, 2, "image: must be one grey channel (2D)", pixel_um, "--pixel-um: must be > 0")
    mask = specimen_of(grey, specimen_mask)
    r0, r1, c0, c1 = inner_square(mask) if specimen_mask == "auto" else (0, grey.shape[0], 0, grey.shape[1])
    t1, t2 = phase_thresholds(grey[mask], thresholds)
    region = phases(grey[r0:r1, c0:c1], t1, t2)
    grain = split_grains(region == REGION_GRAIN, h_pixels)
    im = SectionImage(-1, 0.0, float(pixel_um), (c0 * pixel_um, r0 * pixel_um), region, grain)
    return Analysis((t1, t2), (r0, r1, c0, c1), im, section_statistics(im, min_area_um2))
