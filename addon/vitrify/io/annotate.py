"""Draw a legend and a scale bar onto a rendered PNG (the cutaway): text and boxes in
image space, where a perspective render cannot place them itself, in DejaVu Sans
(matplotlib's font, or the system's). No ``bpy``."""

from __future__ import annotations

from PIL import Image, ImageDraw, ImageFont


def _font(size: int):
    """DejaVu Sans at ``size`` pixels: matplotlib's copy, else the system's, else
    Pillow's built-in font (small, but the figure is still annotated)."""
    paths = []
    try:
        from matplotlib import font_manager

        paths.append(font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans"),
                                           fallback_to_default=True))
    except ImportError:
        pass
    paths.append("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")
    for path in paths:
        try:
            return ImageFont.truetype(path, size)
        except OSError:
            continue
    return ImageFont.load_default()


def annotate_png(path: str, legend=None, scale_bar=None, colour_bar=None) -> None:
    """Draw onto the PNG at ``path`` (in place): ``legend``, a list of (text, RGB or
    None for 'no colour: open space'), in a box at the top left; ``scale_bar``,
    (length in um, its length in pixels, where it holds), at the bottom left;
    ``colour_bar``, a ``colour_scale.ColourScale``, upright in a strip of
    ``colour_bar_width`` added at the right, in the colour of the image's top right
    corner (its background)."""
    with Image.open(path) as im:
        im.load()
        mode = im.mode
        img = im.convert("RGBA")
    w, h = img.size
    if colour_bar is not None:
        wide = Image.new("RGBA", (w + colour_bar_width(w, h, colour_bar), h), img.getpixel((w - 1, 0)))
        wide.paste(img, (0, 0))
        img, x_bar = wide, w
        w = img.size[0]
    size = _size(h)
    font = _font(size)
    overlay = Image.new("RGBA", img.size, (0, 0, 0, 0))
    d = ImageDraw.Draw(overlay)
    pad = round(0.6 * size)
    if legend:
        swatch = size
        line = round(1.45 * size)
        text_w = max(d.textlength(t, font=font) for t, _ in legend)
        box = (pad, pad, pad + 3 * pad + swatch + text_w, pad + 2 * pad + line * len(legend) - (line - swatch))
        d.rectangle(box, fill=(255, 255, 255, 200), outline=(0, 0, 0, 255), width=max(1, size // 12))
        for i, (text, colour) in enumerate(legend):
            x, y = pad + pad, pad + pad + i * line
            if colour is None:  # open space: an empty square
                d.rectangle((x, y, x + swatch, y + swatch), outline=(0, 0, 0, 255), width=max(1, size // 12))
            else:
                d.rectangle((x, y, x + swatch, y + swatch), fill=(*colour, 255), outline=(0, 0, 0, 255),
                            width=max(1, size // 12))
            d.text((x + swatch + pad, y + swatch / 2), text, font=font, fill=(0, 0, 0, 255), anchor="lm")
    if scale_bar:
        length_um, length_px, where = scale_bar
        label = f"{length_um:g} µm {where}"
        bar_h = max(2, round(size / 3))
        text_w = d.textlength(label, font=font)
        x0, y1 = 2 * pad, h - 2 * pad
        width = max(length_px, text_w)
        d.rectangle((x0 - pad, y1 - bar_h - size - 2 * pad, x0 + width + pad, y1 + pad), fill=(255, 255, 255, 200))
        d.rectangle((x0, y1 - bar_h, x0 + length_px, y1), fill=(0, 0, 0, 255))
        d.text((x0, y1 - bar_h - pad // 2), label, font=font, fill=(0, 0, 0, 255), anchor="ld")
    if colour_bar is not None:
        _colour_bar(d, colour_bar, x_bar, w, h, size, font, pad)
    out = Image.alpha_composite(img, overlay)
    out = out if mode == "RGBA" else out.convert("RGB")
    out.save(path, format="PNG")


def colour_bar_width(w: int, h: int, scale=None) -> int:
    """Pixels a colour bar adds at the right of a w x h figure (a renderer draws the
    figure that much narrower, so the annotated PNG keeps its requested width): room
    for ``scale``'s title and tick labels, at least 10.5 font sizes."""
    size = _size(h)
    need = round(10.5 * size)
    if scale is not None:
        font, pad = _font(size), round(0.6 * size)
        d = ImageDraw.Draw(Image.new("RGB", (1, 1)))
        title = max((d.textlength(t, font=font) for t in scale.title), default=0)
        ticks = max(d.textlength(t, font=font) for _, t in scale.ticks())
        need = max(need, round(max(title, round(1.2 * size) + pad + ticks) + 4 * pad))
    return need


def _size(h: int) -> int:
    return max(10, round(h / 36))


def _colour_bar(d, scale, x_left, w, h, size, font, pad) -> None:
    """An upright colour bar in the strip from ``x_left`` to ``w``: the scale's colours
    from its lower limit (bottom) to its upper, ticked at both limits and at zero, its
    title above; triangles at the ends where values beyond the limits are clipped."""
    bar_w, bar_h = round(1.2 * size), round(0.55 * h)
    line = round(1.3 * size)
    x0 = x_left + 2 * pad
    y0 = round(0.5 * (h - bar_h)) + round(0.5 * len(scale.title) * line)
    y1 = y0 + bar_h
    tip = round(0.8 * size)
    for i, text in enumerate(scale.title):
        d.text((x0, y0 - tip - pad - (len(scale.title) - i) * line), text, font=font, fill=(0, 0, 0, 255),
               anchor="la")
    for row in range(bar_h):
        colour = scale.colour_at(1.0 - row / max(bar_h - 1, 1))
        d.line((x0, y0 + row, x0 + bar_w, y0 + row), fill=(*colour, 255))
    d.rectangle((x0, y0, x0 + bar_w, y1), outline=(0, 0, 0, 255), width=max(1, size // 12))
    if scale.clipped_high:
        d.polygon([(x0, y0), (x0 + bar_w, y0), (x0 + bar_w / 2, y0 - tip)], fill=(*scale.colour_at(1.0), 255),
                  outline=(0, 0, 0, 255))
    if scale.clipped_low:
        d.polygon([(x0, y1), (x0 + bar_w, y1), (x0 + bar_w / 2, y1 + tip)], fill=(*scale.colour_at(0.0), 255),
                  outline=(0, 0, 0, 255))
    for frac, text in scale.ticks():
        y = y1 - frac * bar_h
        d.line((x0 + bar_w, y, x0 + bar_w + pad // 2, y), fill=(0, 0, 0, 255), width=max(1, size // 12))
        d.text((x0 + bar_w + pad, y), text, font=font, fill=(0, 0, 0, 255), anchor="lm")
