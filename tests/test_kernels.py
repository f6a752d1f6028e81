"""The loop kernels compiled ahead of time (systems/kernels.py): they
compute what numba's JIT of the same functions computes, bit for bit; a
process that uses them imports neither numba nor SciPy; a module that
cannot be built falls back to the JIT, says so once and is not retried;
and the module's key follows the sources."""

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from drake_smpc.errors import DrakeSmpcWarning
from drake_smpc.systems import kernels
from drake_smpc.systems.auxiliary import law
from drake_smpc.systems.baselines import annc_law
from drake_smpc.systems.mpc import rows

TESTS = Path(__file__).resolve().parent
SYSTEMS = Path(kernels.__file__).resolve().parent


def kernel_results() -> dict[str, np.ndarray]:
    """Every kernel called from Python, on seeded inputs: the torque
    allocation with saturated joints (its LAPACK solve), the barriers, the
    schedules, the MPC's rate rows and the ANNC law."""
    generator = np.random.default_rng(7)
    results: dict[str, list] = {name: [] for name in (
        "allocate_torque", "barrier_bounds", "near_limit_share",
        "scheduled_prediction_gain", "rate_steps", "rate_row_bounds",
        "evaluate_annc", "annc_status",
    )}  # fmt: skip
    for case in range(40):
        n = 3 + case % 5
        square = generator.normal(size=(n, n))
        inertia = np.ascontiguousarray(square @ square.T + n * np.eye(n))
        acceleration = generator.normal(scale=10.0 ** (case % 4), size=n)
        learned = generator.normal(size=n)
        upper = generator.uniform(5.0, 40.0, size=n)
        torque = np.empty(n)
        law.allocate_torque(
            acceleration, learned, inertia, -upper, upper, torque
        )
        results["allocate_torque"].append(torque)
        position, velocity = generator.normal(size=2)
        results["barrier_bounds"].append(
            law.barrier_bounds(position, velocity, -1.4, 1.5, 1.45, 30.0, 20.0)
        )
        speed = generator.normal(size=n)
        limit = np.full(n, 1.5)
        results["near_limit_share"].append(
            law.near_limit_share(speed, limit, 0.1)
        )
        results["scheduled_prediction_gain"].append(
            law.scheduled_prediction_gain(speed, limit, 5.0, 40.0, 0.1)
        )
        state = generator.normal(size=2 * n)
        steps = rows._rate_steps(
            state, -np.full(n, 1.4), np.full(n, 1.4),
            generator.uniform(0.01, 0.1, size=n),
            generator.uniform(0.01, 0.5, size=n),
            0.4, 2.0, generator.uniform(), bool(case % 2),
        )  # fmt: skip
        results["rate_steps"].append(steps)
        results["rate_row_bounds"].append(
            np.concatenate(rows._rate_row_bounds(steps, learned, 5))
        )
        nodes = 2 + case % 7
        out = np.zeros(n + nodes * n)
        status = annc_law.evaluate_annc(
            generator.normal(size=2 * n), generator.normal(size=2 * n),
            generator.normal(size=n), generator.normal(size=nodes * n),
            generator.normal(size=(nodes, 4 * n)), np.full(n, 5.0),
            np.full(n, 20.0), upper, np.array([1.0, 2.0, 10.0, 0.01]), out,
        )  # fmt: skip
        results["evaluate_annc"].append(out)
        results["annc_status"].append(status)
    return {
        name: np.concatenate([np.ravel(value) for value in values])
        for name, values in results.items()
    }


def _run(command: list[str], form: str) -> subprocess.CompletedProcess:
    environment = {**os.environ, kernels.FORM_VARIABLE: form}
    return subprocess.run(
        command, env=environment, capture_output=True, text=True, check=True
    )


def test_this_suite_runs_the_compiled_module():
    # CI builds the module: a machine where it cannot be built fails here,
    # not silently 0.7 s slower at every start.
    assert kernels.kernel_form() == "aot"
    assert type(law.evaluate_law).__name__ == "builtin_function_or_method"


def test_the_compiled_kernels_compute_what_numba_jit_computes(tmp_path):
    script = (
        "import sys, numpy as np; sys.path.insert(0, sys.argv[1]);"
        "from drake_smpc.systems import kernels;"
        "assert kernels.kernel_form() == 'jit';"
        "import test_kernels;"
        "np.savez(sys.argv[2], **test_kernels.kernel_results())"
    )
    _run([sys.executable, "-c", script, str(TESTS), str(tmp_path / "jit.npz")],
         "jit")  # fmt: skip
    jit = np.load(tmp_path / "jit.npz")
    compiled = kernel_results()
    assert sorted(jit.files) == sorted(compiled)
    assert np.any(compiled["allocate_torque"] != 0.0)
    for name, values in compiled.items():
        assert np.array_equal(values, jit[name]), name


def test_a_run_is_the_same_bit_for_bit_and_imports_no_numba_nor_scipy(
    tmp_path, imported_modules
):
    # The whole law, the MPC's rows and the solver's rows, on a disturbed
    # run; the compiled form's process loads neither numba nor SciPy.
    def simulate(form: str, *options: str) -> subprocess.CompletedProcess:
        return _run(
            [sys.executable, *options, "-m", "drake_smpc", "simulate",
             "--scenario", "disturbance", "--duration", "1.0", "--quiet",
             "--no-figures", "--out", str(tmp_path / form)],
            form,
        )  # fmt: skip

    compiled = simulate("aot", "-X", "importtime")
    simulate("jit")
    imported = imported_modules(compiled.stderr)
    assert "drake_smpc.systems.auxiliary.law" in imported
    assert not [
        name for name in imported if name.split(".")[0] in ("numba", "scipy")
    ]
    aot_log = np.load(tmp_path / "aot" / "log.npz")
    jit_log = np.load(tmp_path / "jit" / "log.npz")
    assert sorted(aot_log.files) == sorted(jit_log.files)
    for name in aot_log.files:
        same = np.array_equal(aot_log[name], jit_log[name], equal_nan=True)
        assert same, name


def test_a_module_that_cannot_be_built_falls_back_once(tmp_path, monkeypatch):
    module = "drake_smpc_kernels_x"
    attempts = []

    def failing_build(folder: Path, name: str) -> str:
        attempts.append(name)
        return "error: command 'gcc' failed: No such file or directory"

    monkeypatch.setattr(kernels, "_build", failing_build)
    suffix = ".so"
    with pytest.warns(DrakeSmpcWarning, match="could not be built .*'gcc'"):
        assert kernels._build_once(tmp_path, module, suffix) is None
    assert "gcc" in (tmp_path / f"{module}.failed").read_text()
    # The next process neither retries nor warns again.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert kernels._build_once(tmp_path, module, suffix) is None
    assert attempts == [module]


def test_a_module_another_process_built_is_taken_as_it_is(
    tmp_path, monkeypatch
):
    monkeypatch.setattr(kernels, "_build", pytest.fail)
    built = tmp_path / "drake_smpc_kernels_y.so"
    built.write_bytes(b"")
    name = "drake_smpc_kernels_y"
    assert kernels._build_once(tmp_path, name, ".so") == built


def test_the_key_follows_every_kernel_source(tmp_path):
    for source in (*kernels.KERNEL_SOURCES, "kernels.py"):
        (tmp_path / source).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(SYSTEMS / source, tmp_path / source)
    key = kernels.kernel_key(tmp_path)
    assert key == kernels.kernel_key(SYSTEMS) == kernels.kernel_key()
    for source in (*kernels.KERNEL_SOURCES, "kernels.py"):
        text = (tmp_path / source).read_text()
        (tmp_path / source).write_text(text + "\n")
        assert kernels.kernel_key(tmp_path) != key, source
        (tmp_path / source).write_text(text)


def test_an_unknown_form_is_told_and_the_default_used(monkeypatch):
    monkeypatch.setenv(kernels.FORM_VARIABLE, "llvm")
    with pytest.warns(DrakeSmpcWarning, match="DRAKE_SMPC_KERNELS='llvm'"):
        assert kernels.requested_form() == "aot"
    monkeypatch.setenv(kernels.FORM_VARIABLE, " JIT ")
    assert kernels.requested_form() == "jit"
