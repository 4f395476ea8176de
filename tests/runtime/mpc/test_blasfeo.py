"""$SHOTLANG_BLASFEO: fatrop runs on the BLASFEO library it names, loaded before CasADi's own.

Which BLASFEO a process uses is decided once per process, so each case runs in a fresh one.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import casadi
import pytest

from runtime.mpc import MpcError
from runtime.mpc import blasfeo

REPO = Path(__file__).resolve().parents[3]
CASADI_BLASFEO = Path(casadi.__file__).parent / blasfeo.FATROP_BLASFEO_SONAME

ONE_TICK = """
import json
from benchmarks.mpc import predictions, start_vehicle
from runtime.mpc import Controller
from runtime.mpc.blasfeo import loaded_blasfeo
from tests.plans import cowboy_shot_plan
plan = cowboy_shot_plan()
res = Controller(plan, solver='fast').step(0.0, start_vehicle(plan), predictions(plan, 0.0))
print(json.dumps({'blasfeo': loaded_blasfeo(), 'solved_by': res.solved_by, 'objective': res.objective}))
"""


def _run(code: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-c', code], cwd=REPO, env={**os.environ, **env}, capture_output=True,
                          text=True, timeout=300, check=False)


def test_fatrop_uses_the_named_library_and_never_loads_casadis_own(tmp_path):
    copy = tmp_path / 'libblasfeo-copy.so'
    shutil.copy(CASADI_BLASFEO, copy)
    cache = {'SHOTLANG_CACHE_DIR': str(tmp_path / 'cache')}
    named = _run(ONE_TICK, {blasfeo.BLASFEO_ENV: str(copy), **cache})
    plain = _run(ONE_TICK, {blasfeo.BLASFEO_ENV: '', **cache})
    assert named.returncode == 0, named.stderr
    assert plain.returncode == 0, plain.stderr
    named_out, plain_out = json.loads(named.stdout), json.loads(plain.stdout)
    assert named_out['blasfeo'] == [str(copy)]
    assert plain_out['blasfeo'] == [str(CASADI_BLASFEO.resolve())]
    assert named_out['solved_by'] == plain_out['solved_by'] == 'fatrop'
    assert named_out['objective'] == pytest.approx(plain_out['objective'], rel=1e-12)


def test_naming_it_after_fatrop_has_loaded_is_a_one_line_error(tmp_path):
    code = ONE_TICK + f"""
import os
from runtime.mpc import MpcError
from runtime.mpc.blasfeo import load_configured
os.environ['{blasfeo.BLASFEO_ENV}'] = {str(CASADI_BLASFEO)!r}
try:
    load_configured()
except MpcError as exc:
    print('error:', exc)
"""
    done = _run(code, {blasfeo.BLASFEO_ENV: '', 'SHOTLANG_CACHE_DIR': str(tmp_path)})
    assert done.returncode == 0, done.stderr
    last = done.stdout.strip().splitlines()[-1]
    assert last.startswith(f'error: {blasfeo.BLASFEO_ENV} is set, but this process already loaded BLASFEO')


def test_a_missing_library_is_a_one_line_error(monkeypatch, tmp_path):
    monkeypatch.setenv(blasfeo.BLASFEO_ENV, str(tmp_path / 'nowhere.so'))
    with pytest.raises(MpcError, match=r"SHOTLANG_BLASFEO='.*nowhere.so': no such file"):
        blasfeo.load_configured()
