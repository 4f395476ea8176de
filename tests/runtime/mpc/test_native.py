"""Native solver code: compiled once with gcc, cached on disk, the same answers as CasADi's virtual machine."""

from __future__ import annotations

import os
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from benchmarks.mpc import predictions, start_vehicle
from runtime.mpc import Controller, MpcError
from runtime.mpc import native
from runtime.mpc.native import NlpsolRecipe, native_nlpsols
from tests.plans import cowboy_shot_plan

IPOPT_QUIET = {'print_time': False, 'ipopt.print_level': 0, 'ipopt.sb': 'yes'}


def _recipe(options: dict | None = None, shift: float = 1.0) -> NlpsolRecipe:
    """Rosenbrock's valley moved by a parameter, inside a disc."""
    x, p = ca.SX.sym('x', 2), ca.SX.sym('p')
    f = (shift - x[0]) ** 2 + 100.0 * (x[1] - x[0] ** 2) ** 2 + p * x[0]
    return NlpsolRecipe('rosenbrock', 'ipopt', {'x': x, 'p': p, 'f': f, 'g': ca.sumsqr(x)},
                        options if options is not None else IPOPT_QUIET)


def _solve(fn: ca.Function) -> np.ndarray:
    return np.asarray(fn(x0=[0.0, 0.0], p=0.1, lbg=0.0, ubg=1.5)['x']).ravel()


def _entries(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_a_native_solver_gives_the_virtual_machines_solution_and_the_next_run_loads_it(tmp_path, monkeypatch):
    recipe = _recipe()
    (fn,) = native_nlpsols([recipe], cache=tmp_path)
    reference = ca.nlpsol('reference', recipe.plugin, recipe.nlp, recipe.options)
    np.testing.assert_allclose(_solve(fn), _solve(reference), atol=1e-9)
    assert _entries(tmp_path) == [f'rosenbrock-{recipe.key()}.casadi']

    def no_compiler(*_args: object) -> None:
        raise AssertionError('compiled again')

    monkeypatch.setattr(native, '_compile', no_compiler)
    (again,) = native_nlpsols([_recipe()], cache=tmp_path)
    np.testing.assert_allclose(_solve(again), _solve(reference), atol=1e-9)


def test_the_cache_key_follows_the_expressions_and_the_options():
    assert _recipe().key() == _recipe().key()
    assert _recipe(shift=2.0).key() != _recipe().key()
    assert _recipe({**IPOPT_QUIET, 'ipopt.tol': 1e-4}).key() != _recipe().key()


def test_a_damaged_cache_entry_is_compiled_again(tmp_path):
    recipe = _recipe()
    native_nlpsols([recipe], cache=tmp_path)
    entry = tmp_path / f'rosenbrock-{recipe.key()}.casadi'
    entry.write_bytes(b'not a solver')
    (fn,) = native_nlpsols([recipe], cache=tmp_path)
    assert _solve(fn) == pytest.approx(_solve(ca.nlpsol('reference', 'ipopt', recipe.nlp, recipe.options)), abs=1e-9)
    assert entry.stat().st_size > 1000


def test_compiling_and_loading_leave_no_files_outside_the_cache(tmp_path, monkeypatch):
    work = tmp_path / 'work'
    work.mkdir()
    monkeypatch.chdir(work)
    native_nlpsols([_recipe(shift=3.0)], cache=tmp_path / 'cache')
    native_nlpsols([_recipe(shift=3.0)], cache=tmp_path / 'cache')
    assert _entries(work) == []
    assert not [p for p in native._library_dir().iterdir() if p.suffix in ('.so', '.o')]


def test_without_a_compiler_the_error_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setattr(native, 'COMPILER', 'no-such-cc')
    native._compiler_version.cache_clear()
    try:
        with pytest.raises(MpcError, match="native solver code needs a C compiler: 'no-such-cc' is not on PATH"):
            native_nlpsols([_recipe(shift=4.0)], cache=tmp_path)
    finally:
        native._compiler_version.cache_clear()
    assert _entries(tmp_path) == []


def test_a_failed_compilation_is_one_line_and_caches_nothing(tmp_path):
    recipe = _recipe({**IPOPT_QUIET, 'no_such_option': 1})
    with pytest.raises(MpcError, match='compiling the solver to native code failed: rosenbrock: ') as err:
        native_nlpsols([recipe], cache=tmp_path)
    assert '\n' not in str(err.value)
    assert _entries(tmp_path) == []


def test_the_cache_folder_comes_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(native.CACHE_ENV, str(tmp_path / 'solvers'))
    assert native.cache_dir() == tmp_path / 'solvers'
    monkeypatch.delenv(native.CACHE_ENV)
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path))
    assert native.cache_dir() == tmp_path / 'shotlang' / 'solvers'


def test_a_native_fast_controller_plans_what_the_virtual_machine_plans(tmp_path, monkeypatch):
    monkeypatch.setenv(native.CACHE_ENV, str(tmp_path))
    plan = cowboy_shot_plan(horizon=3)
    heard: list[str] = []
    compiled = Controller(plan, solver='fast', native=True, log=heard.append)
    assert heard[0].startswith('compiling 1 solver(s) to native code with gcc -O1')
    reference = Controller(plan, solver='fast')
    veh = start_vehicle(plan)
    for tick in range(4):  # a cold tick, then warm ones (the compiled solver)
        t = 0.3 * tick
        a, b = compiled.step(t, veh, predictions(plan, t)), reference.step(t, veh, predictions(plan, t))
        assert a.solved_by == b.solved_by == 'fatrop'
        assert a.iterations == b.iterations
        np.testing.assert_allclose(a.p_world, b.p_world, atol=1e-8)
        np.testing.assert_allclose(a.focal_length_m, b.focal_length_m, atol=1e-10)
        veh = replace(a.state_at(1), t_s=t + 0.3)
    assert len(os.listdir(tmp_path)) == 1
