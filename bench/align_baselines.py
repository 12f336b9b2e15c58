"""The methods and tables that the FrameAlign benchmarks share (sim: frame_align.py, real: real_pairs.py).

Every method answers ``T_live_demo`` for a pair with a demo frame, its mask and a live frame; the demo
side is prepared once and not timed (as in the servo loop, where one demo frame meets many live frames).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from fcbt.perception.features import FeatureConfig, FeatureMatcher
from fcbt.perception.flow import DISFlow
from fcbt.perception.frame_align import FrameAlign, FrameAlignConfig, lift_matches
from fcbt.perception.rgbd import RGBDFrame
from fcbt.perception.rigid_fit import RansacConfig, fit_rigid, ransac_rigid


class AlignPair(Protocol):
    """What a method needs of a pair: the demo frame, its foreground mask and the live frame."""

    demo: RGBDFrame
    live: RGBDFrame
    demo_mask: np.ndarray


@dataclass(frozen=True)
class Estimate:
    """One method's answer on one pair: ``T_live_demo`` or None, the wall and CPU time it took (the CPU
    time, on one thread, is what a busy machine does not inflate), its path (FrameAlign: "flow only" or
    "coarse (...)") and its status ("ok", or why there is no transform)."""

    T_live_demo: np.ndarray | None
    ms: float
    cpu_ms: float
    path: str = ""
    status: str = ""
    reason: str = ""


class ZeroMotion:
    name = "zero motion"

    def prepare(self, pair: AlignPair):
        return None

    def estimate(self, prepared, pair: AlignPair) -> np.ndarray | None:
        return np.eye(4)


class FlowKabsch:
    """The paper's FrameAlign: full-image flow, masked, lifted, one plain least-squares fit."""

    name = "flow + Kabsch (paper)"

    def __init__(self) -> None:
        self.flow = DISFlow(preset="medium")

    def prepare(self, pair: AlignPair):
        v, u = np.nonzero(pair.demo_mask & pair.demo.valid_depth)
        return u, v

    def estimate(self, prepared, pair: AlignPair) -> np.ndarray | None:
        u, v = prepared
        flow = self.flow.flow(pair.demo.rgb, pair.live.rgb)
        demo_uv = np.column_stack([u, v]).astype(float)
        live_uv = demo_uv + flow[v, u]
        src, dst = lift_matches(pair.demo, pair.live, demo_uv, live_uv, 0.02, 5.0)
        return fit_rigid(src, dst, min_points=32).T_dst_src


class FeaturesRansac:
    """Sparse features on the demo mask matched into the live image, lifted, and a RANSAC rigid fit."""

    def __init__(self, detector: str) -> None:
        self.name = f"{detector.upper()} + RANSAC"
        self.matcher = FeatureMatcher(FeatureConfig(detector=detector, ratio=0.8))
        self.ransac = RansacConfig(inlier_threshold_m=0.01, min_points=8, min_inlier_ratio=0.3)

    def prepare(self, pair: AlignPair):
        return self.matcher.detect(pair.demo.rgb, pair.demo_mask)

    def estimate(self, prepared, pair: AlignPair) -> np.ndarray | None:
        demo_uv, live_uv = self.matcher.match(prepared, self.matcher.detect(pair.live.rgb))
        src, dst = lift_matches(pair.demo, pair.live, demo_uv, live_uv, 0.02, 5.0)
        return ransac_rigid(src, dst, self.ransac).T_dst_src


class FrameAlignMethod:
    """FrameAlign with one configuration; its path is "flow only" or the coarse detectors it ran."""

    def __init__(self, name: str, config: FrameAlignConfig, flow_backend=None) -> None:
        self.name = name
        self.align = FrameAlign(config, flow_backend)

    def prepare(self, pair: AlignPair):
        return self.align.prepare(pair.demo, pair.demo_mask)

    def estimate(self, prepared, pair: AlignPair) -> tuple[np.ndarray | None, str, str, str]:
        result = self.align.align_prepared(prepared, pair.live)
        detectors = [step.removeprefix("features_") for step in result.timings_ms if step.startswith("features_")]
        path = f"coarse ({'+'.join(detectors)})" if detectors else "flow only"
        return result.T_live_demo, path, str(result.status), result.reason


def run_method(method, pair: AlignPair) -> Estimate:
    """Time one estimate, the demo-side preparation excluded (it is done once per demo frame)."""
    prepared = method.prepare(pair)
    start, start_cpu = time.perf_counter(), time.process_time()
    answer = method.estimate(prepared, pair)
    ms, cpu_ms = (time.perf_counter() - start) * 1e3, (time.process_time() - start_cpu) * 1e3
    if isinstance(answer, tuple):
        return Estimate(answer[0], ms, cpu_ms, *answer[1:])
    return Estimate(answer, ms, cpu_ms, status="ok" if answer is not None else "failed")


def summarise(errors_deg: np.ndarray, errors_mm: np.ndarray, ms: np.ndarray, cpu_ms: np.ndarray) -> dict[str, float]:
    """Table figures for one method; failures count as infinite error (and against every percentage)."""
    ok = np.isfinite(errors_deg)
    return {
        "rot_median_deg": float(np.median(errors_deg)),
        "rot_mean_deg": float(errors_deg[ok].mean()) if ok.any() else float("nan"),
        "tr_median_mm": float(np.median(errors_mm)),
        "tr_mean_mm": float(errors_mm[ok].mean()) if ok.any() else float("nan"),
        **{f"under_{d}deg": float(np.mean(errors_deg < d) * 100) for d in (1, 2, 5)},
        **{f"under_{d}mm": float(np.mean(errors_mm < d) * 100) for d in (10, 20, 50)},
        "failures": int((~ok).sum()),
        "ms_median": float(np.median(ms)),
        "cpu_ms_median": float(np.median(cpu_ms)),
    }


COLUMNS = (
    ("rot med", "deg", "rot_median_deg", "8.2f"),
    ("rot mean", "deg", "rot_mean_deg", "8.2f"),
    ("tr med", "mm", "tr_median_mm", "7.1f"),
    ("tr mean", "mm", "tr_mean_mm", "7.1f"),
    ("<1deg", "%", "under_1deg", "6.0f"),
    ("<2deg", "%", "under_2deg", "6.0f"),
    ("<5deg", "%", "under_5deg", "6.0f"),
    ("<10mm", "%", "under_10mm", "6.0f"),
    ("<20mm", "%", "under_20mm", "6.0f"),
    ("<50mm", "%", "under_50mm", "6.0f"),
    ("fail", "", "failures", "5d"),
    ("ms", "med", "ms_median", "6.1f"),
    ("cpu ms", "med", "cpu_ms_median", "6.1f"),
)


def print_table(title: str, rows: dict[str, dict[str, float]], n_pairs: int, columns=COLUMNS) -> None:
    """One table: a row per method, the given columns (name, unit, summary key, format)."""
    print(f"\n{title} ({n_pairs} pairs)")
    widths = [int(spec.rstrip("dfs").split(".")[0]) for *_, spec in columns]
    print(f"{'method':30s} " + " ".join(f"{name:>{w}s}" for (name, *_), w in zip(columns, widths, strict=True)))
    print(f"{'':30s} " + " ".join(f"{unit:>{w}s}" for (_, unit, *_), w in zip(columns, widths, strict=True)))
    for method, figures in rows.items():
        print(f"{method:30s} " + " ".join(f"{figures[key]:{spec}}" for _, _, key, spec in columns))


def summarise_rows(rows: list[dict], methods: list) -> dict[str, dict[str, float]]:
    """Each method's summary over some per-pair rows."""
    return {
        m.name: summarise(
            np.array([r[m.name]["rot_deg"] for r in rows]),
            np.array([r[m.name]["tr_mm"] for r in rows]),
            np.array([r[m.name]["ms"] for r in rows]),
            np.array([r[m.name]["cpu_ms"] for r in rows]),
        )
        for m in methods
    }
