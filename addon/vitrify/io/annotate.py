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


def annotate_png(path: str, legend=None, scale_bar=None) -> None:
    """Draw onto the PNG at ``path`` (in place): ``legend``, a list of (text, RGB or
    None for 'no colour: open space'), in a box at the top left; ``scale_bar``,
    (length in um, its length in pixels, where it holds), at the bottom left."""
    with Image.open(path) as im:
        im.load()
        mode = im.mode
        img = im.convert("RGBA")
    w, h = img.size
    size = max(10, round(h / 36))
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
    out = Image.alpha_composite(img, overlay)
    out = out if mode == "RGBA" else out.convert("RGB")
    out.save(path, format="PNG")
