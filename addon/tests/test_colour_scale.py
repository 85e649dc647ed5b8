"""The colour scale of fields drawn on the element (vitrify.io.colour_scale) and its
colour bar (vitrify.io.annotate): the limit is a volume-weighted percentile, the map
is centred on zero, colours go to Blender in linear light and come back as the bar's
sRGB."""

import numpy as np
import pytest

from vitrify.io import annotate, colour_scale


def test_the_limit_is_a_percentile_of_the_material_not_of_the_cells():
    # 96 small cells at 1 and 4 large ones at 10: by count the 95th percentile is 1,
    # by volume (the large cells hold 4/5 of it) it is 10.
    values = np.r_[np.ones(96), np.full(4, 10.0), np.nan]
    volumes = np.r_[np.full(96, 0.01), np.full(4, 1.0), 1.0]
    assert colour_scale.symmetric(values, ["t"]).upper == pytest.approx(1.0)
    s = colour_scale.symmetric(values, ["t"], weights=volumes)
    assert (s.lower, s.upper) == (-10.0, 10.0) and not s.clipped_high and not s.clipped_low
    s = colour_scale.symmetric(np.r_[np.linspace(0, 1, 99), 50.0], ["t"])
    assert s.upper < 1 and s.clipped_high and not s.clipped_low
    with pytest.raises(ValueError):
        colour_scale.symmetric([np.nan], ["t"])


def test_colours_are_diverging_about_zero_and_round_trip_through_linear_light():
    s = colour_scale.ColourScale(-2.0, 2.0, ["t"], False, False)
    rgb = s.srgb([-5.0, -2.0, 0.0, 2.0, 5.0, np.nan])
    assert np.allclose(rgb[0], rgb[1]) and np.allclose(rgb[3], rgb[4])  # clipped at the limits
    assert rgb[1][2] > rgb[1][0] and rgb[3][0] > rgb[3][2]              # blue below, red above
    assert np.allclose(rgb[2], 247) and np.allclose(rgb[5], 128)        # near white at 0; NaN grey
    lin = s.linear_rgba([-2.0, 0.0, 2.0])
    back = np.where(lin[:, :3] <= 0.0031308, 12.92 * lin[:, :3], 1.055 * lin[:, :3] ** (1 / 2.4) - 0.055) * 255
    assert np.allclose(back, s.srgb([-2.0, 0.0, 2.0]), atol=1e-6) and np.all(lin[:, 3] == 1)
    assert [t for _, t in s.ticks()] == ["-2", "0", "+2"]


def test_the_colour_bar_widens_the_figure_by_its_strip(tmp_path):
    from PIL import Image

    path = tmp_path / "f.png"
    Image.new("RGB", (300, 240), (200, 200, 200)).save(path)
    s = colour_scale.ColourScale(-1.0, 1.0, ["sigma"], True, False)
    annotate.annotate_png(str(path), colour_bar=s)
    with Image.open(path) as im:
        assert im.size == (300 + annotate.colour_bar_width(300, 240), 240)
        strip = np.asarray(im.convert("RGB"), dtype=int)[:, 300:]
    top, bottom = s.colour_at(1.0), s.colour_at(0.0)
    assert (np.abs(strip - top).sum(axis=2) < 40).sum() > 10      # the bar's red end is drawn
    assert (np.abs(strip - bottom).sum(axis=2) < 6).sum() > 40    # its blue end, with the clipped tip
    assert (np.abs(strip - (200, 200, 200)).sum(axis=2) == 0).mean() > 0.5  # on the figure's background
