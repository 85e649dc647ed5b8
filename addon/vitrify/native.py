"""Loads the compiled core (``_native``) and explains what to do when it cannot.

The add-on is a pure-Python package with one compiled module built by CMake into
this directory. Blender embeds its own Python; the module must have been built for
exactly that interpreter (same major.minor, same platform), which is the usual cause
of a failed import.
"""

from __future__ import annotations

import glob
import os
import platform
import sys
import sysconfig

_HERE = os.path.dirname(os.path.abspath(__file__))


class NativeModuleError(ImportError):
    """The compiled core is missing or does not match the running Python."""


def expected_filename() -> str:
    return "_native" + (sysconfig.get_config_var("EXT_SUFFIX") or ".so")


def diagnose() -> str:
    """One actionable sentence about why ``_native`` cannot be imported."""
    want = expected_filename()
    found = sorted(os.path.basename(p) for p in glob.glob(os.path.join(_HERE, "_native*")))
    running = f"Python {sys.version_info.major}.{sys.version_info.minor} on {platform.machine()}"
    if not found:
        return (f"The Vitrify native module is not built (expected {want} in {_HERE}). "
                f"Run ./setup in the Vitrify checkout to build it.")
    if want not in found:
        return (f"The Vitrify native module was built for another Python ({', '.join(found)}), "
                f"but this is {running} (needs {want}). Rebuild with ./setup, pointing "
                f"CMake at this interpreter (-DPython3_EXECUTABLE).")
    return f"The Vitrify native module {want} exists but failed to load in {running}."


def load():
    """Import and return the native module, or raise NativeModuleError."""
    try:
        from . import _native  # noqa: PLC0415 - imported lazily on purpose
    except ImportError as exc:
        raise NativeModuleError(f"{diagnose()} ({exc})") from exc
    from . import __version__

    if _native.__version__ != __version__:
        raise NativeModuleError(
            f"The Vitrify native module is version {_native.__version__} but the Python "
            f"package is {__version__}: rebuild with ./setup.")
    return _native
