"""Image loading: every format to uint8 RGB/RGBA, EXIF applied, big photos bounded, clear errors."""

from __future__ import annotations

import struct
import warnings
import zlib

import cv2
import numpy as np
import pytest
from PIL import Image

from herdstudio.core.errors import ImageError, MaskError
from herdstudio.core.project.disk import imageio
from herdstudio.core.project.disk.imageio import (
    HARD_MAX_PIXELS,
    image_info,
    load_image,
    load_image_with_info,
    load_mask,
    reduction_factor,
    save_mask,
)


@pytest.fixture
def rgb(rng):
    return rng.integers(0, 256, (30, 40, 3), dtype=np.uint8)


def save(path, array, **kwargs):
    Image.fromarray(array).save(path, **kwargs)
    return path


# ---------------------------------------------------------------------------- formats


def test_rgb_png_is_exact(tmp_path, rgb):
    image = load_image(save(tmp_path / "a.png", rgb))
    assert image.dtype == np.uint8 and image.shape == (30, 40, 3)
    np.testing.assert_array_equal(image, rgb)
    assert image.flags.writeable


def test_rgba_png_keeps_alpha(tmp_path, rng):
    rgba = rng.integers(0, 256, (30, 40, 4), dtype=np.uint8)
    image = load_image(save(tmp_path / "a.png", rgba))
    assert image.shape == (30, 40, 4)
    np.testing.assert_array_equal(image, rgba)


def test_gray_becomes_rgb(tmp_path, rgb):
    gray = rgb[..., 0]
    image = load_image(save(tmp_path / "g.png", gray))
    assert image.shape == (30, 40, 3)
    for c in range(3):
        np.testing.assert_array_equal(image[..., c], gray)


def test_one_bit_becomes_rgb_0_or_255(tmp_path, rgb):
    path = tmp_path / "b.png"
    Image.fromarray(rgb[..., 0] > 127).convert("1").save(path)
    image = load_image(path)
    assert image.shape == (30, 40, 3) and set(np.unique(image)) <= {0, 255}


def test_gray_alpha_becomes_rgba(tmp_path, rgb):
    path = tmp_path / "la.png"
    Image.fromarray(rgb[..., :2].copy(), "LA").save(path)
    image = load_image(path)
    assert image.shape == (30, 40, 4)
    np.testing.assert_array_equal(image[..., 0], rgb[..., 0])
    np.testing.assert_array_equal(image[..., 3], rgb[..., 1])


def test_palette_without_transparency_is_rgb(tmp_path, rgb):
    path = tmp_path / "p.png"
    palette_image = Image.fromarray(rgb).quantize(16)
    palette_image.save(path)
    image = load_image(path)
    assert image.shape == (30, 40, 3)
    np.testing.assert_array_equal(image, np.asarray(palette_image.convert("RGB")))


def test_palette_with_transparency_is_rgba(tmp_path, rgb):
    path = tmp_path / "pt.png"
    palette_image = Image.fromarray(rgb).quantize(16)
    palette_image.save(path, transparency=0)
    image = load_image(path)
    assert image.shape == (30, 40, 4)
    index = np.asarray(palette_image)
    np.testing.assert_array_equal(image[..., 3] == 0, index == 0)


def test_gif_is_rgb_or_rgba(tmp_path, rgb):
    path = tmp_path / "a.gif"
    Image.fromarray(rgb).quantize(32).save(path)
    assert load_image(path).shape[:2] == (30, 40)


def test_16bit_gray_keeps_the_high_byte(tmp_path, rgb):
    gray16 = rgb[..., 0].astype(np.uint16) * 257 + 200  # low byte noise must not matter
    path = tmp_path / "g16.png"
    assert cv2.imwrite(str(path), gray16)
    with Image.open(path) as written:
        assert written.mode.startswith("I")
    image = load_image(path)
    assert image.dtype == np.uint8 and image.shape == (30, 40, 3)
    np.testing.assert_array_equal(image[..., 1], (gray16 >> 8).astype(np.uint8))


@pytest.mark.parametrize("channels", [3, 4])
def test_16bit_color_becomes_8bit(tmp_path, rng, channels):
    rgb16 = rng.integers(0, 65536, (12, 14, channels), dtype=np.uint16)
    path = tmp_path / "c16.png"
    code = cv2.COLOR_RGB2BGR if channels == 3 else cv2.COLOR_RGBA2BGRA
    assert cv2.imwrite(str(path), cv2.cvtColor(rgb16, code))
    image = load_image(path)
    assert image.dtype == np.uint8 and image.shape == (12, 14, channels)
    np.testing.assert_array_equal(image, (rgb16 >> 8).astype(np.uint8))


@pytest.mark.parametrize("suffix", [".jpg", ".tif", ".bmp", ".webp", ".ppm"])
def test_other_formats(tmp_path, rgb, suffix):
    path = save(tmp_path / f"a{suffix}", rgb)
    image = load_image(path)
    assert image.dtype == np.uint8 and image.shape == (30, 40, 3)
    if suffix in (".tif", ".bmp", ".ppm"):
        np.testing.assert_array_equal(image, rgb)


def test_cmyk_jpeg_becomes_rgb(tmp_path, rgb):
    path = tmp_path / "cmyk.jpg"
    Image.fromarray(rgb).convert("CMYK").save(path)
    assert load_image(path).shape == (30, 40, 3)


def test_float_tiff_is_refused(tmp_path):
    path = tmp_path / "f.tif"
    Image.fromarray(np.zeros((4, 4), np.float32), "F").save(path)
    with pytest.raises(ImageError, match="floating-point"):
        load_image(path)


# ---------------------------------------------------------------------------- EXIF orientation

# The stored pixels for each orientation: what a camera writes so that, after the
# transform the tag names, the viewer shows the upright picture ``upright``.
STORED = {
    1: lambda a: a,
    2: lambda a: a[:, ::-1],
    3: lambda a: a[::-1, ::-1],
    4: lambda a: a[::-1],
    5: lambda a: np.swapaxes(a, 0, 1),
    6: lambda a: np.rot90(a, 1),
    7: lambda a: np.swapaxes(a, 0, 1)[::-1, ::-1],
    8: lambda a: np.rot90(a, -1),
}


@pytest.mark.parametrize("orientation", range(1, 9))
def test_exif_orientation_comes_out_upright(tmp_path, orientation):
    upright = np.zeros((40, 60, 3), np.uint8)
    upright[:10, :20] = (255, 0, 0)  # a red block top-left marks "up"
    upright[30:, 45:] = (0, 0, 255)  # a blue block bottom-right
    stored = Image.fromarray(np.ascontiguousarray(STORED[orientation](upright)))
    exif = stored.getexif()
    exif[0x0112] = orientation
    path = tmp_path / f"o{orientation}.jpg"
    stored.save(path, exif=exif.tobytes(), quality=95)
    image = load_image(path)
    assert image.shape == (40, 60, 3)
    assert image[2:8, 2:18, 0].min() > 200 and image[2:8, 2:18, 2].max() < 60
    assert image[32:, 47:, 2].min() > 200 and image[32:, 47:, 0].max() < 60
    info = image_info(path)
    assert (info.width, info.height, info.orientation) == (60, 40, orientation)


# ---------------------------------------------------------------------------- errors


def test_text_file_named_png_gives_a_clear_error(tmp_path):
    path = tmp_path / "notes.png"
    path.write_text("this is not a picture\n")
    with pytest.raises(ImageError, match=r"notes\.png: not an image herdstudio can read"):
        load_image(path)


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(ImageError, match="no such file"):
        load_image(tmp_path / "missing.jpg")
    with pytest.raises(ImageError, match="folder"):
        load_image(tmp_path)


@pytest.mark.parametrize("suffix", [".png", ".jpg"])
def test_truncated_files_give_image_error(tmp_path, rng, suffix):
    noise = rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
    data = save(tmp_path / f"full{suffix}", noise).read_bytes()
    for cut in (8, 30, 200, len(data) // 3, len(data) // 2):
        path = tmp_path / f"cut{cut}{suffix}"
        path.write_bytes(data[:cut])
        with pytest.raises(ImageError, match=path.name):
            load_image(path)


def test_eps_is_not_opened(tmp_path):
    path = tmp_path / "evil.png"
    path.write_bytes(b"%!PS-Adobe-3.0 EPSF-3.0\n%%BoundingBox: 0 0 10 10\n")
    with pytest.raises(ImageError, match="not an image"):
        load_image(path)


# ---------------------------------------------------------------------------- big photos


def png_header_only(path, width, height):
    """A PNG whose header claims ``width`` x ``height`` but holds no pixels."""

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))
    return path


def test_photo_above_the_hard_cap_is_refused_before_decoding(tmp_path):
    path = png_header_only(tmp_path / "huge.png", 14000, 11000)  # 154 MP
    with pytest.raises(ImageError, match="megapixels"):
        load_image(path)
    with pytest.raises(ImageError, match="huge.png"):
        image_info(path)


def test_decompression_bomb_gives_image_error(tmp_path):
    path = png_header_only(tmp_path / "bomb.png", 60000, 60000)  # above Pillow's own limit
    with pytest.raises(ImageError, match="bomb.png: image too large.*megapixels"):
        load_image(path)


def test_96_megapixel_photo_is_reported_at_half_size_without_warnings(tmp_path):
    path = png_header_only(tmp_path / "big.png", 12000, 8000)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no DecompressionBombWarning escapes
        info = image_info(path)
    assert (info.original_width, info.original_height) == (12000, 8000)
    assert (info.width, info.height, info.factor, info.scale) == (6000, 4000, 2, 0.5)
    assert HARD_MAX_PIXELS > 12000 * 8000


@pytest.mark.parametrize("suffix", [".png", ".jpg"])
def test_soft_cap_reduces_by_an_integer_factor(tmp_path, rng, suffix):
    photo = rng.integers(0, 256, (200, 301, 3), dtype=np.uint8)
    path = save(tmp_path / f"p{suffix}", photo)
    image, info = load_image_with_info(path, max_pixels=10_000)
    assert info.factor == 3 and image.shape == (67, 101, 3) == info.shape
    assert image.shape[0] * image.shape[1] <= 10_000
    assert image_info(path, max_pixels=10_000) == info
    assert load_image(path, max_pixels=None).shape == (200, 301, 3)
    if suffix == ".png":  # a box filter: the mean colour is kept
        np.testing.assert_allclose(image.mean(), photo.mean(), atol=2)


def test_soft_cap_with_exif_rotation_swaps_the_reduced_size(tmp_path, rng):
    stored = Image.fromarray(rng.integers(0, 256, (100, 160, 3), dtype=np.uint8))
    exif = stored.getexif()
    exif[0x0112] = 6
    path = tmp_path / "r.jpg"
    stored.save(path, exif=exif.tobytes())
    image, info = load_image_with_info(path, max_pixels=4000)
    assert image.shape == (info.height, info.width, 3) == (80, 50, 3)
    assert (info.original_width, info.original_height) == (100, 160)


def test_reduction_factor_is_the_smallest_that_fits(rng):
    for _ in range(300):
        w, h = (int(v) for v in rng.integers(1, 20000, 2))
        cap = int(rng.integers(1, 5_000_000))
        f = reduction_factor(w, h, cap)
        assert -(-w // f) * -(-h // f) <= cap
        if f > 1:
            assert -(-w // (f - 1)) * -(-h // (f - 1)) > cap
    assert reduction_factor(100, 100, None) == 1


def test_default_cap_keeps_common_cameras_at_full_size():
    assert reduction_factor(9504, 6336, imageio.DEFAULT_MAX_PIXELS) == 1  # 60 MP
    assert reduction_factor(12000, 8000, imageio.DEFAULT_MAX_PIXELS) == 2


def test_real_photo_loads(shared_data):
    photo = shared_data / "herd-photos" / "horses.jpg"
    image, info = load_image_with_info(photo)
    assert image.dtype == np.uint8 and image.shape == info.shape and image.shape[2] == 3


# ---------------------------------------------------------------------------- masks


def test_save_mask_writes_8bit_single_channel_0_255(tmp_path, rng):
    mask = rng.random((21, 13)) > 0.5
    path = tmp_path / "m.png"
    save_mask(path, mask)
    stored = Image.open(path)
    assert stored.mode == "L" and stored.size == (13, 21)
    assert set(np.unique(np.asarray(stored))) == {0, 255}
    np.testing.assert_array_equal(load_mask(path), mask)


def test_load_mask_uses_alpha_when_present(tmp_path, rng):
    rgba = np.zeros((10, 12, 4), np.uint8)
    rgba[..., :3] = 255  # white everywhere: only alpha tells the shape
    rgba[2:5, 3:9, 3] = 200
    rgba[6, 6, 3] = 100  # below the threshold
    mask = load_mask(save(tmp_path / "a.png", rgba))
    assert mask.dtype == bool and mask.shape == (10, 12)
    assert mask.sum() == 18 and not mask[6, 6]


def test_load_mask_uses_gray_otherwise(tmp_path):
    rgb = np.zeros((8, 8, 3), np.uint8)
    rgb[1:4, 1:4] = 255
    rgb[5, 5] = 100
    mask = load_mask(save(tmp_path / "g.png", rgb))
    assert mask.sum() == 9


def test_empty_mask_is_a_mask_error(tmp_path):
    path = save(tmp_path / "e.png", np.zeros((5, 5), np.uint8))
    with pytest.raises(MaskError, match="e.png"):
        load_mask(path)
    assert not load_mask(path, allow_empty=True).any()


def test_save_mask_refuses_non_bool(tmp_path):
    with pytest.raises(MaskError):
        save_mask(tmp_path / "m.png", np.ones((3, 3), np.uint8))
    with pytest.raises(MaskError):
        save_mask(tmp_path / "m.png", np.ones((3, 3, 1), bool))
    assert list(tmp_path.iterdir()) == []
