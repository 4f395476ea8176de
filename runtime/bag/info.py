"""``shot bag info``: what a bag holds, as text."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from runtime.bag.reader import open_reader


def bag_info(path: str | Path) -> str:
    """Topics, types, message counts, duration and the embedded script's name of the bag at ``path``."""
    path = Path(path)
    problems: list[str] = []
    reader, _target, _rec, tmp = open_reader(path, problems)
    try:
        topics = reader.topics
        name = ''
        plan_conns = [c for c in reader.connections if c.topic == '/shot/plan']
        if plan_conns:
            for conn, _ns, data in reader.messages(connections=plan_conns):
                try:
                    name = json.loads(reader.deserialize(data, conn.msgtype).data).get('name', '')  # type: ignore[attr-defined]
                except (ValueError, AttributeError):
                    name = '(unreadable plan)'
                break
        count = reader.message_count
        duration_s = reader.duration * 1e-9 if count else 0.0
        start_s = reader.start_time * 1e-9 if count else 0.0
        lines = [f'bag:      {path}',
                 f'format:   {"ROS 2" if reader.is2 else "ROS 1"}',
                 f'script:   {name or "(none stored)"}',
                 f'duration: {duration_s:.3f} s (start {start_s:.3f} s since epoch)',
                 f'messages: {count}',
                 'topics:']
        width = max((len(t) for t in topics), default=0)
        for topic, info in sorted(topics.items()):
            lines.append(f'  {topic:<{width}}  {info.msgcount:>7}  {info.msgtype}')
        lines += [f'warning:  {p}' for p in problems]
        return '\n'.join(lines) + '\n'
    finally:
        reader.close()
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
