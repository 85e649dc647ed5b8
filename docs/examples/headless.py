"""Generate an element, cut it open and render its figures without opening Blender's
window:

    blender -b --factory-startup --python-exit-code 1 --python docs/examples/headless.py -- OUT [SPEC.toml]

OUT is a folder that does not exist yet; SPEC a spec file (default: the defaults).
"""

import sys

import addon_utils
import bpy

addon_utils.enable("vitrify", default_set=True)
from vitrify.blender import api  # noqa: E402  (after the add-on is enabled)

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
out = args[0]
spec = args[1] if len(args) > 1 else None

bpy.context.scene.render.resolution_x = 1920  # the user's own setting: the figures leave it


def progress(stage, fraction):
    print(f"\r{stage} {100 * fraction:3.0f} %", end="", flush=True)  # return False to cancel


coll = api.generate(spec, output_dir=out, progress=progress)
r = api.report(coll)
print(f"\n{r['grains_in_box']} grains, grain {r['grain_volume_fraction']:.3f}, bond {r['bond_volume_fraction']:.3f}")
api.cut(coll, axis="y")  # through the middle; position_um=... for another plane
api.render_cutaway(coll, f"{out}/cutaway.png", engine="workbench", resolution=(640, 480))
api.render_section(coll, f"{out}/section.png", resolution=(640, 480))
print("figures in", api.output_dir(coll))
