"""The one reader of grey images (CT slices, micrographs): full depth kept (8 and 16
bit of either byte order, 32-bit integer, float), only colour converted to 8-bit
grey, the file checked to be a regular file and its pixel count bounded before it is
decoded."""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import InputError
from ..files import check_regular

# Decoded pixels allowed per image (a 4 GB 8-bit image; a 16-bit one takes twice).
MAX_PIXELS = 4 * 1024 ** 3


def read_grey(path: str, what: str = "image", error: type[InputError] = InputError) -> np.ndarray:
    """The grey values of one image as a 2D array of the image's own depth."""
    from PIL import Image, UnidentifiedImageError

    check_regular(path, what, error=error)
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
                return np.asarray(grey)
    except InputError:
        raise
    except UnidentifiedImageError as exc:
        raise error(f"{what} {path}: not an image PIL can read ({exc})") from None
    except (OSError, ValueError, SyntaxError, EOFError) as exc:  # damaged
        raise error(f"{what} {path}: cannot read it ({type(exc).__name__}: {exc})") from None
