"""CT volumes from files: a folder of PNG/TIFF slices, a multi-page TIFF, raw data
with a NRRD header (``.nhdr`` + raw file, or an attached ``.nrrd``), or ``.npy``.
The result is a (z, y, x) array and the voxel size in um (which the user gives:
slice images do not carry it).

Large volumes are not copied: ``.npy`` and raw NRRD data are memory-mapped, and a
slice folder is read slice by slice into one preallocated array.
"""

from __future__ import annotations

import glob
import math
import os
import re
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..files import MEMORY_SHARE, check_regular, machine_memory


class VolumeError(InputError):
    """A volume that cannot be read; the message names the path and the reason."""


@dataclass
class Volume:
    data: np.ndarray      # (z, y, x), integer or float grey values
    voxel_size_um: float
    source: str


_SLICE_SUFFIXES = (".png", ".tif", ".tiff")


def natural_key(s: str):
    """Sort key that orders numbered names by number (slice_2 before slice_10)."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)]


def read_volume(path: str, voxel_size_um: float) -> Volume:
    if not (voxel_size_um > 0) or not np.isfinite(voxel_size_um):
        raise VolumeError(f"voxel_size_um: must be > 0, got {voxel_size_um!r}")
    if os.path.isdir(path):
        data = _read_slices(path)
    elif not os.path.exists(path):
        raise VolumeError(f"{path}: no such file or folder")
    else:
        check_regular(path, "CT volume", error=VolumeError)
        ext = os.path.splitext(path)[1].lower()
        if ext not in (".npy", ".tif", ".tiff", ".nrrd", ".nhdr"):
            raise VolumeError(f"{path}: unknown volume type {ext!r} (a slice folder, .tif, .nrrd/.nhdr or .npy)")
        try:
            if ext == ".npy":
                data = np.load(path, mmap_mode="r")  # allow_pickle stays False: data, not code
            elif ext in (".tif", ".tiff"):
                import tifffile

                with tifffile.TiffFile(path) as tf:  # the shape first: a compressed file may be small
                    _check_voxels(path, tf.series[0].shape)
                data = tifffile.memmap(path) if _tiff_mappable(path) else tifffile.imread(path)
            else:
                data = _read_nrrd(path)
        except VolumeError:
            raise
        except (ValueError, OSError, EOFError, KeyError, IndexError, TypeError, OverflowError, MemoryError) as exc:
            raise VolumeError(f"{path}: cannot read the volume ({type(exc).__name__}: {exc})") from None
    if data.ndim != 3:
        raise VolumeError(f"{path}: a volume needs three dimensions, got shape {data.shape}")
    _check_voxels(path, data.shape)
    from ..io.images import grey_values

    grey_values(data, "CT volume", path, VolumeError)
    if min(data.shape) < 2:
        raise VolumeError(f"{path}: volume of shape {data.shape} is too thin")
    return Volume(data, float(voxel_size_um), path)


# Bytes per voxel the segmentation holds at once (labels, distances, masks): a volume
# that would need more than three quarters of the machine is refused before the work.
BYTES_PER_VOXEL = 16


def _check_voxels(path: str, shape) -> None:
    voxels = math.prod(int(n) for n in shape)
    memory = machine_memory()
    if voxels * BYTES_PER_VOXEL > MEMORY_SHARE * memory:
        raise VolumeError(f"{path}: {' x '.join(map(str, shape))} voxels would need about "
                          f"{voxels * BYTES_PER_VOXEL / 1e9:.3g} GB to segment, more than three quarters of this "
                          f"machine's {memory / 1e9:.3g} GB: crop or downsample the volume")


def _tiff_mappable(path: str) -> bool:
    import tifffile

    try:
        with tifffile.TiffFile(path) as tf:
            return tf.series[0].dataoffset is not None and len(tf.pages) > 1
    except (ValueError, TypeError, AttributeError):
        return False


def _read_slices(folder: str) -> np.ndarray:
    from ..io.images import read_grey

    files = sorted((f for f in glob.glob(os.path.join(folder, "*")) if f.lower().endswith(_SLICE_SUFFIXES)),
                   key=lambda f: natural_key(os.path.basename(f)))
    if not files:
        raise VolumeError(f"{folder}: no slice images ({', '.join(_SLICE_SUFFIXES)})")
    def grey(f):
        return read_grey(f, "slice", VolumeError)

    first = grey(files[0])
    out = np.empty((len(files),) + first.shape, dtype=first.dtype)
    for k, f in enumerate(files):
        a = grey(f)
        if a.shape != first.shape or a.dtype != first.dtype:
            raise VolumeError(f"{f}: slice of shape {a.shape} and type {a.dtype}, the first is {first.shape} {first.dtype}")
        out[k] = a
    return out


_NRRD_TYPES = {"uchar": "u1", "unsigned char": "u1", "uint8": "u1", "char": "i1", "int8": "i1",
               "short": "i2", "int16": "i2", "ushort": "u2", "unsigned short": "u2", "uint16": "u2",
               "int": "i4", "int32": "i4", "uint": "u4", "unsigned int": "u4", "uint32": "u4",
               "float": "f4", "double": "f8"}


def _read_nrrd(path: str) -> np.ndarray:
    check_regular(path, "CT volume", error=VolumeError)
    with open(path, "rb") as fh:
        raw = fh.read(65536)
    if not raw.startswith(b"NRRD"):
        raise VolumeError(f"{path}: not a NRRD header")
    ends = [(i, n) for i, n in ((raw.find(b"\n\n"), 2), (raw.find(b"\r\n\r\n"), 4)) if i >= 0]
    head_end, sep = min(ends) if ends else (-1, 0)
    head = raw[:head_end if head_end >= 0 else len(raw)].decode("ascii", errors="replace")
    fields = {}
    for line in head.splitlines()[1:]:
        if ":" in line and not line.startswith("#"):
            k, v = line.split(":", 1)
            fields[k.strip().lower()] = v.strip().lstrip("=").strip()
    try:
        dtype = np.dtype(_NRRD_TYPES[fields["type"].lower()])
        sizes = [int(s) for s in fields["sizes"].split()]
    except KeyError as exc:
        raise VolumeError(f"{path}: NRRD header without a supported {exc} field") from None
    except ValueError:
        raise VolumeError(f"{path}: NRRD 'sizes' must be whole numbers, got {fields['sizes']!r}") from None
    if any(n < 1 for n in sizes):
        raise VolumeError(f"{path}: NRRD 'sizes' must be positive, got {fields['sizes']!r}")
    if "line skip" in fields or "lineskip" in fields:
        raise VolumeError(f"{path}: NRRD 'line skip' is not supported")
    try:
        skip = int(fields.get("byte skip", fields.get("byteskip", "0")))
    except ValueError:
        raise VolumeError(f"{path}: NRRD 'byte skip' must be a whole number") from None
    if skip < 0:
        raise VolumeError(f"{path}: NRRD 'byte skip: -1' is not supported")
    if fields.get("encoding", "raw") != "raw":
        raise VolumeError(f"{path}: NRRD encoding {fields['encoding']!r} is not supported (raw only)")
    if len(sizes) != 3:
        raise VolumeError(f"{path}: NRRD of dimension {len(sizes)}, 3 expected")
    if dtype.itemsize > 1:
        endian = fields.get("endian", "little")
        if endian not in ("little", "big"):
            raise VolumeError(f"{path}: NRRD 'endian' must be little or big, got {endian!r}")
        dtype = dtype.newbyteorder("<" if endian == "little" else ">")
    if "data file" in fields or "datafile" in fields:
        data_path = os.path.join(os.path.dirname(path), fields.get("data file", fields.get("datafile")))
        offset = skip
    else:
        if head_end < 0:
            raise VolumeError(f"{path}: NRRD header without its end (an empty line) in the first 64 KiB")
        data_path, offset = path, head_end + sep + skip
    shape = tuple(reversed(sizes))  # NRRD lists the fastest axis first: x y z
    _check_voxels(path, shape)
    need = offset + math.prod(shape) * dtype.itemsize  # Python integers: no overflow
    if not os.path.isfile(data_path) or os.path.getsize(data_path) < need:
        raise VolumeError(f"{data_path}: raw data shorter than the header's {shape} x {dtype}")
    return np.memmap(data_path, dtype=dtype, mode="r", offset=offset, shape=shape)
