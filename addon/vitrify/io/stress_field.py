"""The stress field 'vitrify properties' leaves in an element's folder (stress.vtu
beside properties.json), checked before it is drawn: it must be there and be of the
element now in the folder. No ``bpy``."""

from __future__ import annotations

import json
import os

from ..errors import InputError

PROPERTIES, STRESS_VTU = "properties.json", "stress.vtu"


def check(folder: str, option: str = "--field stress") -> dict:
    """The folder's properties.json when its stress.vtu is of the folder's element;
    an InputError naming ``option`` and what to run otherwise."""
    from ..files import sha256_file

    props, vtu = os.path.join(folder, PROPERTIES), os.path.join(folder, STRESS_VTU)
    if not (os.path.isfile(props) and os.path.isfile(vtu)):
        raise InputError(f"{option}: {folder} has no stress field (properties.json and stress.vtu): "
                         f"run 'vitrify properties {folder}' first")
    try:
        with open(props, encoding="utf-8") as fh:
            doc = json.load(fh)
        element = doc["element_sha256"]
        doc["bridge_stress"]["axis"], doc["bridge_stress"]["boundary"]
    except (OSError, ValueError, KeyError, TypeError):
        raise InputError(f"{option}: {props}: not a 'vitrify properties' document; run "
                         f"'vitrify properties {folder}' again") from None
    if element != sha256_file(os.path.join(folder, "element.vtu")):
        raise InputError(f"{option}: {props} is of another element (element.vtu changed since): run "
                         f"'vitrify properties {folder}' again")
    return doc
