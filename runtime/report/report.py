"""write_report: summary.json, plots, preview video, key frames and report.html of one flight."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from runtime.report.errors import ReportError
from runtime.report.html import write_html
from runtime.report.metrics import summarize_series
from runtime.report.plots import write_plots
from runtime.report.series import build_series
from runtime.report.video import write_video_from_ticks
from runtime.tick import Tick
from shotlang.plan import Plan


@dataclass
class ReportPaths:
    """Files of a written report (all inside one folder)."""

    html: Path
    summary: Path
    video: Path | None
    plots: list[Path] = field(default_factory=list)
    keyframes: list[Path] = field(default_factory=list)

    def all(self) -> list[Path]:
        """Every file written."""
        return [self.html, self.summary, *([self.video] if self.video else []), *self.plots, *self.keyframes]


def write_report(plan: Plan, ticks: Sequence[Tick], out_dir: Path | str, video: bool = True,
                 preview: Path | None = None, keyframes: Sequence[tuple[str, float, Path]] | None = None,
                 note: str = '', run_info: dict[str, Any] | None = None) -> ReportPaths:
    """Write the report of ``ticks`` into ``out_dir``.

    The preview video and key frames come from the ticks' cine frames (replay) unless the
    caller already recorded them while flying (dry-run passes ``preview`` and ``keyframes``).
    ``run_info`` (wall time, seed, ...) is stored under ``run`` in summary.json.
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        msg = f'cannot create report folder {str(out)!r}: {exc.strerror}'
        raise ReportError(msg) from None
    if not ticks:
        msg = 'no ticks to report: the flight produced nothing'
        raise ReportError(msg)
    ser = build_series(plan, ticks)
    summary = summarize_series(plan, ser)
    if run_info is not None:
        summary['run'] = run_info
    summary_path = out / 'summary.json'
    summary_path.write_text(json.dumps(summary, indent=1, allow_nan=False) + '\n', encoding='utf-8')
    plots = write_plots(plan, ser, out)
    if keyframes is None:
        has_frames = any(tk.cine_frame is not None for tk in ticks)
        if has_frames:
            rec = write_video_from_ticks(plan, ticks, out, video=video)
            keyframes = rec.keyframes.paths
            preview = rec.video_path if video and rec.video_path.exists() else None
        else:
            keyframes = []
    html_path = write_html(plan, summary, out, plots, preview if video else None, keyframes, extra=note)
    return ReportPaths(html_path, summary_path, preview if video else None, [p for _, p in plots],
                       [p for _, _, p in keyframes])
