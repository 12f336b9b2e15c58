"""What a servo run leaves for a person to look at: side-by-side panels, an MP4 and a contact sheet."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np


def servo_panel(demo_rgb: np.ndarray, mask: np.ndarray, live_rgb: np.ndarray, lines: list[str]) -> np.ndarray:
    """Demo with its mask outline | live | 50/50 blend, with status text, as one BGR image."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    demo_bgr = cv2.cvtColor(demo_rgb, cv2.COLOR_RGB2BGR)
    live_bgr = cv2.cvtColor(live_rgb, cv2.COLOR_RGB2BGR)
    blend = cv2.addWeighted(demo_bgr, 0.5, live_bgr, 0.5, 0.0)
    for image in (demo_bgr, blend):
        cv2.drawContours(image, contours, -1, (0, 255, 255), 1)
    panel = np.hstack([demo_bgr, live_bgr, blend])
    for i, line in enumerate(lines):
        cv2.putText(panel, line, (6, 16 + 16 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(panel, line, (6, 16 + 16 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return panel


def write_video_and_sheet(panels: list[np.ndarray], out_dir: Path, fps: int) -> tuple[str, str]:
    """``video.mp4`` of all panels and ``contact_sheet.png`` of the first, middle and last; their names."""
    video_path = out_dir / "video.mp4"
    height, width = panels[0].shape[:2]
    writer = cv2.VideoWriter(str(video_path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (width, height))
    if not writer.isOpened():
        raise RuntimeError(f"cannot open a video writer for {video_path}")
    for panel in panels:
        writer.write(panel)
    writer.release()
    picks = sorted({0, len(panels) // 2, len(panels) - 1})
    cv2.imwrite(str(out_dir / "contact_sheet.png"), np.vstack([panels[i] for i in picks]))
    return video_path.name, "contact_sheet.png"
