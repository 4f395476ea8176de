"""report.html: one page that opens offline, with the metric tables, plots, video and key frames.

Images and the video sit beside the page and are referenced by relative paths, so the folder
can be moved, zipped or opened from a file manager.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from shotlang.plan import Plan

_CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1100px; color: #222; }
h1 { margin-bottom: 0.1em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.4em 0 1em 0; font-size: 0.92em; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f3f3f3; }
.muted { color: #777; } .bad { color: #b00; font-weight: bold; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
.keys { display: flex; flex-wrap: wrap; gap: 8px; } .keys figure { margin: 0; width: 32%; }
.keys img { width: 100%; } figcaption { font-size: 0.85em; color: #555; }
video { max-width: 100%; background: #000; }
"""


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return '<span class="muted">–</span>'
    if isinstance(value, float):
        return f'{value:.{digits}f}'
    return html.escape(str(value))


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    th = ''.join(f'<th>{html.escape(h)}</th>' for h in head)
    body = ''.join('<tr>' + ''.join(f'<td>{_fmt(c)}</td>' for c in row) + '</tr>' for row in rows)
    return f'<table><tr>{th}</tr>{body}</table>'


def _pct(value: float | None) -> float | None:
    return None if value is None else 100.0 * value


def metrics_tables(block: dict[str, Any]) -> str:
    """HTML tables of one metrics block (a sequence or the whole shot) of summary.json."""
    parts: list[str] = []
    comp = block.get('composition', {})
    if comp:
        rows = [(k, v['mean_px'], v['max_px'], v['mean_abs_u_px'], v['mean_abs_v_px'], _pct(v['in_frame_fraction']))
                for k, v in comp.items()]
        parts.append(_table(['framed point', 'mean error (px)', 'max error (px)', 'mean |Δu| (px)',
                             'mean |Δv| (px)', 'in frame (%)'], rows))
    rows2: list[tuple[Any, ...]] = []
    dof = block.get('dof', {})
    if 'near' in dof:
        rows2.append(('DoF near limit Dn (m)', dof['near']['mean_abs_m'], dof['near']['max_abs_m'], ''))
    if 'far' in dof:
        rows2.append(('DoF far limit Df (m)', dof['far']['mean_abs_m'], dof['far']['max_abs_m'],
                      f"Df = ∞ {100 * dof['far']['infinite_fraction']:.0f} % of ticks"))
    for name, v in block.get('view', {}).items():
        rows2.append((f'viewpoint of {name} (deg)', v['viewpoint_mean_deg'], v['viewpoint_max_deg'], ''))
        if v['distance_mean_abs_m'] is not None:
            rows2.append((f'distance to {name} (m)', v['distance_mean_abs_m'], v['distance_max_abs_m'], ''))
    if block.get('focal_length'):
        rows2.append(('focal length (mm)', block['focal_length']['mean_abs_mm'], block['focal_length']['max_abs_mm'], ''))
    if rows2:
        parts.append(_table(['error', 'mean |error|', 'max |error|', ''], rows2))
    tg = block.get('targets', {})
    if tg:
        parts.append(_table(['target', 'centre in frame (%)', 'image height mean (px)', 'min (px)', 'max (px)'],
                            [(k, _pct(v['in_frame_fraction']), v['image_height_mean_px'], v['image_height_min_px'],
                              v['image_height_max_px']) for k, v in tg.items()]))
    mo = block.get('motion', {})
    if mo:
        parts.append(_table(['drone', 'max speed (m/s)', 'plan following mean (m)', 'plan following max (m)'],
                            [('', mo.get('max_speed_m_s'), mo.get('plan_following_mean_m'),
                              mo.get('plan_following_max_m'))]))
    cl = block.get('clearance', {})
    sv = block.get('solver', {})
    parts.append(_table(
        ['ticks', 'min distance to obstacles (m)', 'min distance to targets (m)', 'solve p50 (ms)',
         'solve p99 (ms)', 'mean iterations', 'solved by', 'failures', 'fallbacks', 'holds',
         'ticks with a lost target'],
        [(block.get('ticks'), cl.get('min_obstacle_m'), cl.get('min_target_m'), sv.get('p50_ms'), sv.get('p99_ms'),
          sv.get('mean_iterations'), ', '.join(f'{k} {n}' for k, n in sv.get('solved_by', {}).items()),
          sv.get('failures'), sv.get('fallbacks'), sv.get('holds'), sv.get('ticks_with_lost_target'))]))
    pe = block.get('perception')
    if pe:
        parts.append(_table(
            ['perception vs truth', 'position RMSE (m)', 'velocity RMSE (m/s)', 'yaw RMSE (deg)'],
            [(name, t.get('position_rmse_m'), t.get('velocity_rmse_m_s'), t.get('yaw_rmse_deg'))
             for name, t in pe['targets'].items()]))
        parts.append(f'<p class="muted">{pe["detections_per_tick"]:.2f} detections per tick.</p>'
                     if pe.get('detections_per_tick') is not None else '')
    return '\n'.join(parts)


def write_html(plan: Plan, summary: dict[str, Any], out_dir: Path, plots: Sequence[tuple[str, Path]],
               video: Path | None, keyframes: Sequence[tuple[str, float, Path]], extra: str = '') -> Path:
    """Write out_dir/report.html referencing the plots, video and key frames by relative path."""
    out_dir = Path(out_dir)

    def rel(p: Path) -> str:
        return html.escape(Path(p).resolve().relative_to(out_dir.resolve()).as_posix())

    total = summary['total']
    allp = total.get('composition_all_points', {})
    head = (f'<h1>{html.escape(plan.name)}</h1>'
            f'<p class="muted">{len(plan.segments)} sequences, {summary["duration_s"]:.1f} s of shot, '
            f'{total["ticks"]} ticks of ΔT = {plan.controller.dt_s:g} s, horizon N = {plan.controller.horizon_steps}, '
            f'solver {html.escape(plan.controller.solver)}. {extra}</p>'
            f'<p>Composition error over all framed points: mean {_fmt(allp.get("mean_px"), 1)} px, '
            f'max {_fmt(allp.get("max_px"), 1)} px.</p>')
    body = [head]
    if video is not None:
        body.append(f'<h2>Preview</h2><video controls preload="metadata" src="{rel(video)}"></video>'
                    '<p class="muted">Thirds grid; crosses: desired positions; circles: actual positions; '
                    'boxes: targets.</p>')
    body.append('<h2>Whole shot</h2>' + metrics_tables(total))
    for seq in summary['sequences']:
        body.append(f'<h2>Sequence {html.escape(seq["name"])} '
                    f'<span class="muted">[{seq["t0_s"]:.1f} s, {seq["t1_s"]:.1f} s)</span></h2>')
        body.append(metrics_tables(seq))
        keys = [k for k in keyframes if k[0] == seq['name']]
        if keys:
            figs = ''.join(f'<figure><img src="{rel(p)}" alt="key frame at {t:.1f} s">'
                           f'<figcaption>t = {t:.1f} s</figcaption></figure>' for _, t, p in keys)
            body.append(f'<div class="keys">{figs}</div>')
    body.append('<h2>Plots</h2>')
    for title, path in plots:
        body.append(f'<figure><img src="{rel(path)}" alt="{html.escape(title)}">'
                    f'<figcaption>{html.escape(title)} (solid: actual, dashed: desired; '
                    'vertical dashed lines: sequence switches)</figcaption></figure>')
    body.append('<p class="muted">Machine-readable metrics: <a href="summary.json">summary.json</a>.</p>')
    page = ('<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
            f'<title>{html.escape(plan.name)} - shot report</title><style>{_CSS}</style></head><body>'
            + '\n'.join(body) + '</body></html>\n')
    path = out_dir / 'report.html'
    path.write_text(page, encoding='utf-8')
    return path
