"""The masked template search: a flat-coloured object found where it moved and turned in the image."""

import cv2
import numpy as np
import pytest

from fcbt.perception.template_search import TemplateSearchConfig, search_template

SIZE = (240, 320)
RED = (200, 40, 50)


def textured_background(seed: int) -> np.ndarray:
    noise = np.random.default_rng(seed).uniform(0, 255, (*SIZE, 3)).astype(np.float32)
    return np.clip(cv2.GaussianBlur(noise, (0, 0), 3.0) * 1.5 + 40, 0, 255).astype(np.uint8)


def square(centre, side_px: float, angle_deg: float) -> np.ndarray:
    """The corners (4x2) of a square turned by angle_deg about its centre."""
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * side_px / 2
    angle = np.deg2rad(angle_deg)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return corners @ rotation.T + np.asarray(centre, float)


def draw(image: np.ndarray, corners: np.ndarray) -> np.ndarray:
    image = image.copy()
    cv2.fillConvexPoly(image, np.round(corners * 16).astype(np.int32), RED, lineType=cv2.LINE_AA, shift=4)
    return image


def demo_and_mask(seed: int = 0):
    corners = square((100, 80), 30, 0)
    demo = draw(textured_background(seed), corners)
    mask = np.zeros(SIZE, np.uint8)
    cv2.fillConvexPoly(mask, np.round(corners).astype(np.int32), 1)
    return demo, mask.astype(bool)


def mapped_centre_and_corner_error(match, live_corners: np.ndarray) -> float:
    """Largest distance (px) between where the match sends the demo square's corners and the live
    square's corners, over the square's four rotational symmetries."""
    demo_corners = square((100, 80), 30, 0)
    sent = match.live_uv(demo_corners)
    return min(np.abs(sent - np.roll(live_corners, k, axis=0)).max() for k in range(4))


@pytest.mark.parametrize("centre, angle_deg", [((220, 150), 20.0), ((60, 190), -35.0), ((100, 80), 0.0)])
def test_a_flat_square_is_found_where_it_moved_and_turned(centre, angle_deg):
    demo, mask = demo_and_mask()
    live_corners = square(centre, 30, angle_deg)
    live = draw(textured_background(1), live_corners)
    match = search_template(demo, mask, live)
    assert match is not None
    assert mapped_centre_and_corner_error(match, live_corners) < 4.0


def test_an_object_partly_out_of_view_is_found():
    demo, mask = demo_and_mask()
    live_corners = square((310, 120), 30, 10.0)  # a third of it beyond the right edge
    match = search_template(demo, mask, draw(textured_background(1), live_corners))
    assert match is not None
    assert mapped_centre_and_corner_error(match, live_corners) < 4.0


def test_the_expected_scale_finds_an_object_seen_from_farther_away():
    demo, mask = demo_and_mask()
    live_corners = square((200, 60), 21, 15.0)  # 0.7 times the demo's size
    live = draw(textured_background(1), live_corners)
    match = search_template(demo, mask, live, expected_scale=0.7)
    assert match is not None and match.scale == pytest.approx(0.7)
    assert mapped_centre_and_corner_error(match, live_corners) < 4.0


def test_no_object_in_view_gives_none():
    demo, mask = demo_and_mask()
    assert search_template(demo, mask, textured_background(1)) is None


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="max_search_scale"):
        TemplateSearchConfig(max_search_scale=0.0)
    with pytest.raises(ValueError, match="min_visible_fraction"):
        TemplateSearchConfig(min_visible_fraction=1.5)
