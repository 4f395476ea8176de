"""`shot dry-run`, `shot replay` and `shot bag`: the commands that fly and score shots."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from shotlang.cli import main
from tests.shotlang.paths import E3_PATH

BROKEN = Path(__file__).parent / 'broken' / 'E002_misspelt_key.yaml'


@pytest.fixture(scope='module')
def flown(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The first 1.5 s of the dolly zoom, flown through the CLI with true target poses."""
    out = tmp_path_factory.mktemp('e3')
    status = main(['dry-run', str(E3_PATH), '-o', str(out), '--duration', '1.5s', '--no-video',
                   '--perception', 'truth', '--quiet'])
    assert status == 0
    return out


def test_dry_run_writes_a_report_a_summary_and_a_bag(flown: Path) -> None:
    summary = json.loads((flown / 'summary.json').read_text(encoding='utf-8'))
    assert summary['flown_s'] == pytest.approx(1.5)
    assert summary['sequences'][0]['ticks'] == 5  # 1.5 s at ΔT = 0.3 s
    assert (flown / 'report.html').is_file()
    assert (flown / 'flight').is_dir()


def test_dry_run_refuses_a_script_with_lint_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['dry-run', str(BROKEN), '-o', str(tmp_path), '--quiet']) == 1
    err = capsys.readouterr().err
    assert 'error[E002]' in err
    assert 'fix them before flying' in err
    assert not (tmp_path / 'summary.json').exists()


def test_dry_run_duration_needs_a_time_unit(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['dry-run', str(E3_PATH), '-o', str(tmp_path), '--duration', '10', '--quiet']) == 1
    assert "--duration '10': must be a time with its unit" in capsys.readouterr().err


def test_replay_scores_the_dry_runs_bag_with_the_same_metrics(flown: Path, tmp_path: Path) -> None:
    assert main(['replay', str(flown / 'flight'), '-o', str(tmp_path)]) == 0
    flownsum = json.loads((flown / 'summary.json').read_text(encoding='utf-8'))
    replayed = json.loads((tmp_path / 'summary.json').read_text(encoding='utf-8'))
    a = flownsum['total']['composition']['actor.nose']['mean_px']
    b = replayed['total']['composition']['actor.nose']['mean_px']
    assert b == pytest.approx(a, rel=0.01)


def test_bag_info_names_the_topics_and_the_embedded_script(flown: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['bag', 'info', str(flown / 'flight')]) == 0
    out = capsys.readouterr().out
    assert '/drone/odom' in out
    assert 'dolly-zoom' in out
