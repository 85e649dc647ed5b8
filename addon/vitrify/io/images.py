"""The one reader of grey images (CT slices, micrographs): full depth kept (8 and 16
bit of either byte order, 32-bit integer, float), only colour converted to 8-bit
grey, the file checked to be a regular file and its pixel count bounded before it is
decoded. TIFF files are read by tifffile (exact for every sample type, unsigned 32-bit
and 64-bit float included), other formats by PIL."""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..errors import InputError
from ..files import check_regular

# Decoded pixels allowed per image: 16384 x 16384 (a micrograph is rarely a tenth of
# it); the analysis holds several arrays of the image's size.
MAX_PIXELS = 2 ** 28


def grey_values(a: np.ndarray, what: str, path: str, error: type[InputError] = InputError) -> np.ndarray:
    """``a`` if it holds grey values Vitrify can threshold: numbers (no strings,
    records or dates) and, for floats, finite ones."""
    if a.dtype.kind not in "biuf":
        raise error(f"{what} {path}: values of type {a.dtype} are not grey values (numbers)")
    if a.dtype.kind == "f" and not np.isfinite(a).all():
        raise error(f"{what} {path}: holds NaN or infinite values")
    return a


def read_grey(path: str, what: str = "image", error: type[InputError] = InputError) -> np.ndarray:
    """The grey values of one image as a 2D array of the image's own depth."""
    check_regular(path, what, error=error)
    if os.path.splitext(path)[1].lower() in (".tif", ".tiff"):
        return grey_values(_read_tiff(path, what, error), what, path, error)
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            # PIL warns of large images (DecompressionBombWarning); the bound is ours.
            warnings.simplefilter("ignore")
            Image.MAX_IMAGE_PIXELS = None
            with Image.open(path) as im:
                w, h = im.size
                if w * h > MAX_PIXELS:
                    raise error(f"{what} {path}: {w} x {h} pixels, more than the {MAX_PIXELS} allowed")
                grey = im if im.mode in ("L", "F") or im.mode.startswith("I") else im.convert("L")
                return grey_values(np.asarray(grey), what, path, error)
    except InputError:
        raise
    except UnidentifiedImageError as exc:
        raise error(f"{what} {path}: not an image PIL can read ({exc})") from None
    except (OSError, ValueError, SyntaxError, EOFError) as exc:  # damaged
        raise error(f"{what} {path}: cannot read it ({type(exc).__name__}: {exc})") from None


def _read_tiff(path: str, what: str, error) -> np.ndarray:
    import tifffile

    try:
        with tifffile.TiffFile(path) as tf:
            if len(tf.pages) != 1:
                raise error(f"{what} {path}: a TIFF of {len(tf.pages)} pages; an image (a slice) is one page "
                            "(give a multi-page TIFF as a CT volume)")
            page = tf.pages[0]
            shape = page.shape
            if int(np.prod(shape)) > MAX_PIXELS * (3 if len(shape) == 3 else 1):
                raise error(f"{what} {path}: {' x '.join(map(str, shape))} samples, more than the {MAX_PIXELS} "
                            "pixels allowed")
            a = page.asarray()
    except InputError:
        raise
    except Exception as exc:  # tifffile raises many kinds on damaged files
        raise error(f"{what} {path}: cannot read it as TIFF ({type(exc).__name__}: {exc})") from None
    if a.ndim == 3 and a.shape[-1] in (3, 4):  # colour: to 8-bit grey as PIL's "L" (ITU-R 601-2 luma)
        rgb = a[..., :3].astype(np.float64)
        if a.dtype.kind in "ui" and a.dtype.itemsize > 1:
            rgb *= 255.0 / np.iinfo(a.dtype).max
        a = np.clip(np.rint(rgb @ np.array([0.299, 0.587, 0.114])), 0, 255).astype(np.uint8)
    if a.ndim != 2:
        raise error(f"{what} {path}: a TIFF image of shape {a.shape}; one grey channel (2D) expected")
    return a
