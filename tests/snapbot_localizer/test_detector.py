"""Marker detection on OpenCV-drawn discs: sub-pixel centres, and what is not a marker."""
import cv2
import numpy as np
import pytest

from snapbot_localizer.detector import MarkerDetector


def scene(synth, discs, noise=0.0, seed=0):
    img = np.zeros((480, 640, 3), np.uint8)
    img[:] = synth.FLOOR_RGB
    for uv, r, rgb in discs:
        synth.draw_disc(img, uv, r, rgb)
    if noise:
        rng = np.random.default_rng(seed)
        img = np.clip(img + rng.normal(0, noise, img.shape), 0, 255).astype(np.uint8)
    return img


def test_subpixel_centres_beat_hough_grid(synth):
    """Moments refine Hough's centre to a fraction of a pixel, with noise, radius 4..15 px."""
    rng = np.random.default_rng(1)
    det = MarkerDetector()
    err, hough_err = [], []
    for k in range(40):
        uv = rng.uniform([30, 30], [560, 450])
        r = rng.uniform(4, 15)
        img = scene(synth, [(uv, r, synth.YELLOW_RGB), (uv + [45, 3], r, synth.BLUE_RGB)], noise=8, seed=k)
        found = det.detect(img)
        assert len(found['yellow']) == 1 and len(found['blue']) == 1
        y, b = found['yellow'][0], found['blue'][0]
        err += [np.hypot(y.u - uv[0], y.v - uv[1]), np.hypot(b.u - uv[0] - 45, b.v - uv[1] - 3)]
        hough_err.append(np.hypot(y.hough_uv[0] - uv[0], y.hough_uv[1] - uv[1]))
        assert abs(y.radius - r) < 2.0
    assert max(err) < 0.35
    assert np.mean(err) < 0.5 * np.mean(hough_err)


def test_bgr_order_swaps_colours(synth):
    img = scene(synth, [((200, 200), 10, synth.YELLOW_RGB), ((300, 200), 10, synth.BLUE_RGB)])
    det = MarkerDetector()
    rgb = det.detect(img, 'rgb')
    bgr = det.detect(cv2.cvtColor(img, cv2.COLOR_RGB2BGR), 'bgr')
    for c in ('yellow', 'blue'):
        assert (rgb[c][0].u, rgb[c][0].v) == pytest.approx((bgr[c][0].u, bgr[c][0].v))


@pytest.mark.parametrize('gain, offset', [(0.45, 0), (1.0, 45), (1.3, -20)])
def test_found_under_dimmer_or_brighter_light(synth, gain, offset):
    img = scene(synth, [((123.3, 301.7), 9, synth.YELLOW_RGB), ((400.2, 80.9), 9, synth.BLUE_RGB)])
    img = np.clip(img.astype(float) * gain + offset, 0, 255).astype(np.uint8)
    found = MarkerDetector().detect(img)
    assert (found['yellow'][0].u, found['yellow'][0].v) == pytest.approx((123.3, 301.7), abs=0.5)
    assert (found['blue'][0].u, found['blue'][0].v) == pytest.approx((400.2, 80.9), abs=0.5)


def test_shapes_and_colours_that_are_not_markers(synth):
    """Squares, lines, rings and specks of marker colour, and red or grey discs, are not markers."""
    img = scene(synth, [((100, 100), 10, (220, 40, 40)), ((200, 100), 10, (200, 200, 200)),
                        ((300, 100), 10, (40, 40, 40))])
    cv2.rectangle(img, (380, 60), (410, 90), synth.YELLOW_RGB, -1)
    cv2.line(img, (50, 300), (300, 420), synth.BLUE_RGB, 4)
    cv2.circle(img, (500, 300), 14, synth.YELLOW_RGB, 2)
    for k in range(30):
        img[200 + 3 * k, 40 + 17 * k] = synth.BLUE_RGB
    found = MarkerDetector().detect(img)
    assert found == {'yellow': [], 'blue': []}
