"""Rules of the cost weights."""

from __future__ import annotations

from collections.abc import Iterable

from shotlang.compile import Compiled
from shotlang.diagnostics import Diagnostic
from shotlang.rules._common import make, seq_span
from shotlang.rules.registry import rule


@rule('W601', 'all-weights-zero', severity='warning')
def all_weights_zero(compiled: Compiled) -> Iterable[Diagnostic]:
    """A sequence whose weights are all zero (or that sets no goal at all): the MPC has nothing to pursue.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m, weight: {rotation: 0, distance: 0}}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m, weight: {rotation: 100, distance: 10}}
    """
    plan = compiled.plan
    assert plan is not None
    for i, seg in enumerate(plan.segments):
        weights = [w for t in seg.frame for w in (t.weight_u, t.weight_v)]
        weights += [w for v in seg.view for w in (v.weight_rotation, v.weight_distance)]
        if seg.focus is not None:
            weights += [seg.focus.weight_near, seg.focus.weight_far]
        if seg.focal_length is not None:
            weights.append(seg.focal_length.weight)
        if not any(w > 0 for w in weights):
            what = 'all its weights are zero' if weights else 'it sets no frame, focus, focal_length or view goal'
            yield make(compiled, seq_span(compiled, i), 'W601', f'sequence `{seg.name}` gives the controller nothing to '
                       f'do: {what}', 'give at least one goal a positive weight', severity='warning')
