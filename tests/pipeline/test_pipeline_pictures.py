"""pipeline/png.py, font.py, picture.py, colours.py: the report pictures,
without Blender. PNGs are decoded here with zlib and struct."""

import struct
import zlib

import numpy as np
import pytest

from subdivision_schemes.pipeline import colours, font, picture, png


def read_png(path):
    """(height, width, 3) uint8 of an 8-bit RGB PNG with filter 0 rows; checks
    the signature and every chunk's CRC."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, chunks = 8, []
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, payload = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        assert crc == zlib.crc32(kind + payload) & 0xFFFFFFFF, kind
        chunks.append((kind, payload))
        pos += 12 + length
    assert [k for k, _ in chunks] == [b"IHDR", b"IDAT", b"IEND"]
    width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    assert (depth, colour, interlace) == (8, 2, 0)
    raw = np.frombuffer(zlib.decompress(chunks[1][1]), np.uint8).reshape(height, 1 + 3 * width)
    assert (raw[:, 0] == 0).all()                         # filter type 0 on every row
    return raw[:, 1:].reshape(height, width, 3)


def test_png_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    pixels = rng.integers(0, 256, (7, 11, 3), dtype=np.uint8)
    png.write_png(tmp_path / "a.png", pixels)
    np.testing.assert_array_equal(read_png(tmp_path / "a.png"), pixels)


def test_png_of_floats_rounds_and_clips(tmp_path):
    floats = np.array([[[0.0, 0.5, 1.0], [-1.0, 2.0, 0.2]]])
    png.write_png(tmp_path / "f.png", floats)
    np.testing.assert_array_equal(read_png(tmp_path / "f.png"),
                                  [[[0, 128, 255], [0, 255, 51]]])


def test_font_draws_its_glyphs():
    canvas = np.ones((5, 7))
    font.draw_text(canvas, "1-", (0, 0), 1, colour=0.0)
    ink = canvas == 0.0
    assert ink[:, :3].tolist() == [[c == "#" for c in row] for row in
                                   ".#. ##. .#. .#. ###".split()]
    assert not ink[:, 3].any()                            # one blank column between glyphs
    assert ink[:, 4:].tolist() == [[c == "#" for c in row] for row in
                                   "... ... ### ... ...".split()]


def test_font_scales_aligns_and_clips():
    assert font.text_width("ABC", 2) == 22
    canvas = np.zeros((20, 40))
    font.draw_text(canvas, "I", (0, 20), 2, align="centre", colour=1.0)
    cols = np.flatnonzero(canvas.any(axis=0))
    assert (cols.min(), cols.max()) == (17, 22)           # 6 px wide, centred on 20
    assert np.flatnonzero(canvas.any(axis=1)).max() == 9  # 5 rows x 2
    right = np.zeros((5, 20))
    font.draw_text(right, "II", (0, 20), 1, align="right", colour=1.0)
    assert np.flatnonzero(right.any(axis=0)).max() == 19
    clipped = np.zeros((5, 20))
    font.draw_text(clipped, "IIII", (0, 0), 1, colour=1.0, clip=(0, 9))
    assert np.flatnonzero(clipped.any(axis=0)).max() == 6    # the glyph at 8..10 is left out
    font.draw_text(clipped, "unknown ~", (0, 0), 1, colour=1.0)   # lower case, unknown: no error


def test_heat_colours_run_blue_to_red():
    colors = colours.heat_colors([0.0, 1.0, 2.0])
    assert colors.shape == (3, 4) and colors.dtype == np.float32
    np.testing.assert_allclose(colors[0], [0, 0, 1, 1])
    np.testing.assert_allclose(colors[2], [1, 0, 0, 1])
    assert (colours.heat_colors([0.0, 0.0]) == [0, 0, 1, 1]).all()     # all 0: blue
    ramp = colours.heat_ramp(2.0, n=4)                  # the stops: blue, green, yellow, red
    np.testing.assert_allclose(ramp, [[0, 0, 1], [0, 1, 0], [1, 1, 0], [1, 0, 0]], atol=1e-6)
    values = np.linspace(0, 1, 11)
    np.testing.assert_allclose(colours.linear_to_srgb(colours.srgb_to_linear(values)), values)


@pytest.mark.parametrize("size", [48, 320])
def test_picture_layout(size):
    """Four panels, a title over each, a face count under each, the colour bar
    under the two heat panels, a ring where asked."""
    height, width = picture.picture_shape(size)
    top, bottom = picture.strip_heights(size)
    assert (height, width) == (size + top + bottom, 4 * size)
    values = (0.2, 0.5, 0.6, 0.8)
    panels = [np.full((size, size, 3), v, np.float32) for v in values]
    ramp = colours.heat_ramp(1.0)
    out = picture.compose(panels, ["CAGE", "LOOP L1 FRONT", "LOOP L1 BACK", "CATMULL-CLARK L1"],
                          [6, 96, 96, 24], ramp, 0.25, size, note="DISTANCE",
                          rings=[(2, size / 2, size / 2)])
    assert out.shape == (height, width, 3)
    for k, value in enumerate(values):
        part = out[top:top + size, k * size:(k + 1) * size]
        if k == 2:                                     # the ring: black and white pixels
            assert (part == 0).any() and (part == 1).any()
            assert (part[0, 0] == np.float32(value)).all()
        else:
            np.testing.assert_array_equal(part, np.float32(value))
        assert (out[:top, k * size:(k + 1) * size] < 1).any()        # a title over each
        assert (out[top + size:, k * size:(k + 1) * size] < 1).any()  # a count under each
    legend = out[top + size:]
    s = picture.font_scale(size)
    bar = legend[9 * s, size + size // 10 + 1:3 * size - size // 10 - 1]
    assert bar[0, 2] > 0.9 and bar[-1, 0] > 0.9           # blue on the left, red on the right
    for k in (0, 3):                                      # no bar under cage and Catmull-Clark
        part = legend[:, k * size:(k + 1) * size]
        assert (part.max(axis=2) - part.min(axis=2) < 0.1).all()


def test_scale_note():
    assert picture.scale_note(0.0169, 3.78) == "DISTANCE (TOP = 0.45% OF DIAGONAL)"
    assert picture.scale_note(0.1, 0.0) == "DISTANCE"
