"""The modal operator in Blender's event loop (a UI Blender under a virtual display):
the run in its worker thread while the event loop turns, the progress the run
reported, the element at the end, Cancel restoring the scene. Nothing here depends on
how fast the machine is: the progress values are the ones the job recorded, not the
ones a timer happened to sample."""

import json
import os
import shutil
import subprocess

import bpy
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SPEC = os.path.join(os.path.dirname(HERE), "addon", "tests", "data", "small.toml")


def test_modal_generate_and_cancel_in_the_event_loop(tmp_path):
    xvfb = shutil.which("xvfb-run")
    assert xvfb, "xvfb-run is needed for the UI scenarios (./setup installs xvfb)"
    out = tmp_path / "ui.json"
    proc = subprocess.run([xvfb, "-a", "-s", "-screen 0 1280x1024x24", bpy.app.binary_path, "--factory-startup",
                           "--enable-event-simulate",
                           "--python", os.path.join(HERE, "ui_scenarios.py"), "--", str(out), SPEC],
                          capture_output=True, text=True, timeout=600)
    assert out.exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    r = json.loads(out.read_text())
    assert r["errors"] == [], r["errors"]
    assert r["generate_invoke"] == ["RUNNING_MODAL"]  # returned at once: the run is in the worker thread
    # The progress the run reported (recorded by the job, whatever the machine's speed).
    assert {"grains", "packing", "mesh", "bond"} <= set(r["generate_stages"]), r["generate_stages"]
    assert r["generate_fractions"] > 3
    # The operator returned while the run was still going (in its worker thread); not
    # a count of event-loop turns, which depends on the machine's load.
    assert r["generate_running_after_invoke"]
    assert r["generate_error"] is None
    assert r["after_generate"][0] == r["before_generate"][0] + 4  # Grains, Bond bridges, Bond, Box
    # The view framed on the new element (1 unit = 1 mm): centred on its box, the whole
    # of it in sight, zooming in to a bridge not clipped.
    v = r["view"]
    lo, hi = np.array(v["box_um"][:3]) / 1e3, np.array(v["box_um"][3:]) / 1e3
    diag = float(np.linalg.norm(hi - lo))
    assert v["location"] == pytest.approx(list((lo + hi) / 2), abs=1e-6)
    assert diag < v["distance"] < 3 * diag
    assert v["clip_start"] <= diag / 100 + 1e-9
    # What the 3D view shows: the element (amber grains, blue-green bond), not a wall of
    # one colour from inside it.
    from PIL import Image

    px = np.asarray(Image.open(r["screenshot"]).convert("RGB"), dtype=float) / 255
    h, w, _ = px.shape
    centre = px[h // 4: 3 * h // 4, w // 4: 3 * w // 4]
    amber = (centre[..., 0] > centre[..., 2] + 0.1)
    assert 0.02 < amber.mean() < 0.9, amber.mean()
    assert centre.std() > 0.05
    assert r["cancel_invoke"] == ["RUNNING_MODAL"] and r["cancel_op"] == ["FINISHED"]
    # Render figures in the background: returned while Blender still renders, the
    # figures written, the scene without any camera or light of it.
    assert r["render_invoke"] == ["RUNNING_MODAL"] and r["render_error"] is None
    assert r["render_running_after_invoke"]
    assert r["render_objects_after"] == r["render_objects_during"]
    assert not any(n.startswith("Vitrify") for n in r["render_objects_after"])  # no rig (its names)
    assert r["render_images"] == ["Vitrify cutaway", "Vitrify section"]
    # Stopped while rendering: no half-written figure, nothing left behind.
    assert r["render_cancel_error"] == "cancelled"
    assert not [n for n in r["render_cancel_files"] if "partial" in n], r["render_cancel_files"]
    assert "section.png" not in r["render_cancel_files"]
    # Every label fits its column in the sidebar at its default width. Blender draws a
    # label in the property split's first 40 % of the panel's width (the region less
    # a widget unit each side), less its text margin of 0.4 widget units; a boolean's
    # text beside its checkbox in the other 60 %, less the box and 0.6 units. Both
    # calibrated on this window's screenshots: 'Max sweeps' (65 px) was drawn whole and
    # 'R (eq. 1) min' (69 px) cut; 'Skip occluded' (76 px) whole, 'Skip wide gaps'
    # (81 px) cut.
    sb = r["sidebar"]
    unit = 20 * sb["ui_scale"]
    content = sb["width"] - 2 * unit
    label_room = 0.4 * content - 0.4 * unit
    box_room = 0.6 * content - unit - 0.6 * unit
    assert 65 < label_room < 69 and 76 < box_room < 81, (sb["width"], label_room, box_room)
    too_long = {t: w for t, w in sb["widths"]["label"].items() if w > label_room}
    assert not too_long, f"labels cut at {label_room:.0f} px: {too_long}"
    too_long = {t: w for t, w in sb["widths"]["checkbox"].items() if w > box_room}
    assert not too_long, f"checkbox texts cut at {box_room:.0f} px: {too_long}"
    assert r["cancel_error"] == "Cancelled"
    assert r["after_cancel"] == r["before_cancel"]  # the scene as it was
    print(f"cancel stopped the run {r['cancel_seconds']:.3f} s after the request")
