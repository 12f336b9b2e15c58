"""Objects in a live frame coloured like a demo frame's masked object, and which of them the demo's is.

A twin of the object (another box of its colour beside it) can draw a cold alignment onto itself: the flow and
the consensus favour whichever of the two matches better, not the one the demo's placement makes likelier. This
module finds the look-alikes and, keeping the one nearest the demo's placement of the object (where the demo frame
shows it, seen from where the live camera is), hides the others from the alignment.

A pixel is coloured like the object where its chromaticity is commoner among the demo mask's pixels than among
the rest of the demo frame (a histogram of chromaticity, so brightness and shading do not count); connected
regions of such pixels with depth are the look-alikes, each with its area as the camera sees it and its centre
in the camera frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from fcbt.perception import se3
from fcbt.perception.rgbd import RGBDFrame, with_region_hidden


@dataclass(frozen=True)
class LookAlikeConfig:
    """How look-alikes are found.

    chroma_bins: histogram bins per chromaticity axis (red and green shares of the pixel's sum).
    min_area_share: a region counts from this share of the demo object's area (in m² as the camera sees it:
    fragments, a corner of an object at the image's edge, count less).
    """

    chroma_bins: int = 32
    min_area_share: float = 1.0 / 3.0


@dataclass(frozen=True)
class LookAlike:
    """A connected region coloured like the object: its area as the camera sees it (m²), its centre in the
    camera frame (m; the mean pixel lifted at the region's median depth) and its number in the frame's label
    image."""

    area_m2: float
    centre_cam: np.ndarray
    label: int


def chroma_bin(rgb: np.ndarray, bins: int) -> np.ndarray:
    """Each pixel's chromaticity histogram bin (red share by green share)."""
    total = np.maximum(rgb.astype(np.float32).sum(axis=2), 1.0)
    red = np.minimum((rgb[..., 0] / total * bins).astype(np.intp), bins - 1)
    green = np.minimum((rgb[..., 1] / total * bins).astype(np.intp), bins - 1)
    return red * bins + green


def object_colours(rgb: np.ndarray, mask: np.ndarray, bins: int) -> np.ndarray:
    """Per chromaticity bin, whether the demo mask's pixels fall in it more often than the rest of the frame's."""
    pixel_bins = chroma_bin(rgb, bins)
    on_object = np.bincount(pixel_bins[mask], minlength=bins * bins) / max(int(mask.sum()), 1)
    elsewhere = np.bincount(pixel_bins[~mask], minlength=bins * bins) / max(int((~mask).sum()), 1)
    return on_object > elsewhere


def coloured_regions(frame: RGBDFrame, colours: np.ndarray, bins: int) -> tuple[np.ndarray, list[LookAlike]]:
    """The connected regions of ``frame`` in the object's colours that have depth: a label image (0: none,
    ``k + 1``: the k-th region) and the regions."""
    coloured = ndimage.binary_opening(colours[chroma_bin(frame.rgb, bins)])
    labels, count = ndimage.label(coloured)
    camera = frame.camera
    kept = np.zeros(count + 1, np.intp)
    regions = []
    for label, window in enumerate(ndimage.find_objects(labels), start=1):
        inside = labels[window] == label
        depth = frame.depth[window][inside]
        valid = depth[depth > 0]
        if valid.size < 3:
            continue
        z = float(np.median(valid))
        filled = np.where(depth > 0, depth, z)
        v, u = np.nonzero(inside)
        u_mean, v_mean = u.mean() + window[1].start, v.mean() + window[0].start
        centre = np.array([(u_mean - camera.cx) * z / camera.fx, (v_mean - camera.cy) * z / camera.fy, z])
        area = float((filled.astype(np.float64) ** 2).sum() / (camera.fx * camera.fy))
        regions.append(LookAlike(area, centre, len(regions) + 1))
        kept[label] = len(regions)
    return kept[labels], regions


@dataclass(frozen=True)
class LookAlikes:
    """The demo frame's object as the colour model finds it, the live frame's regions like it (each at least
    the configured share of its area) and the live frame's label image (see ``coloured_regions``)."""

    demo_object: LookAlike
    live: tuple[LookAlike, ...]
    live_labels: np.ndarray

    def nearest(self, T_demo_live: np.ndarray) -> LookAlike:
        """The live look-alike nearest where the demo frame shows the object, the live camera's pose taken
        into account: ``T_demo_live`` maps the live camera frame into the demo camera frame (both cameras'
        poses in the robot's base frame: where the object would be had it stayed where the demo had it)."""

        def distance(region: LookAlike) -> float:
            return float(
                np.linalg.norm(
                    se3.transform_points(T_demo_live, region.centre_cam[None])[0] - self.demo_object.centre_cam
                )
            )

        return min(self.live, key=distance)

    def others_hidden(self, live: RGBDFrame, T_demo_live: np.ndarray, margin_px: int = 3) -> RGBDFrame:
        """The live frame with every look-alike but the nearest (and ``margin_px`` around each, for the edges
        the colour model misses) painted over from its surroundings and its depth made invalid: an alignment on
        it sees one object of the object's colours, as in a world without twins."""
        keep = self.nearest(T_demo_live).label
        others = np.isin(self.live_labels, [region.label for region in self.live if region.label != keep])
        return with_region_hidden(live, others, margin_px)


@dataclass(frozen=True)
class DemoColours:
    """A demo frame's object for look-alike searches: its colours (per chromaticity bin, see
    ``object_colours``) and the object as they find it in its own frame."""

    colours: np.ndarray
    demo_object: LookAlike


def demo_colours(demo: RGBDFrame, mask: np.ndarray, config: LookAlikeConfig = LookAlikeConfig()) -> DemoColours | None:
    """The demo side of a look-alike search, computed once per demo frame and object; None when the colour
    model does not find the object in its own frame (the mask is empty or its colours are the background's)."""
    colours = object_colours(demo.rgb, mask, config.chroma_bins)
    demo_labels, demo_regions = coloured_regions(demo, colours, config.chroma_bins)
    overlap = np.bincount(demo_labels[mask], minlength=len(demo_regions) + 1)[1:]
    if not overlap.any():
        return None
    return DemoColours(colours, demo_regions[int(np.argmax(overlap))])


def find_look_alikes(demo: DemoColours, live: RGBDFrame, config: LookAlikeConfig = LookAlikeConfig()) -> LookAlikes:
    """The demo's object and its look-alikes in the live frame."""
    live_labels, live_regions = coloured_regions(live, demo.colours, config.chroma_bins)
    big_enough = tuple(
        region for region in live_regions if region.area_m2 >= config.min_area_share * demo.demo_object.area_m2
    )
    return LookAlikes(demo.demo_object, big_enough, live_labels)
