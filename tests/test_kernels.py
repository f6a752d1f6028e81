"""The loop kernels compiled ahead of time (systems/kernels.py): they
compute what numba's JIT of the same functions computes, bit for bit; a
process that uses them imports neither numba nor SciPy; a module that
cannot be built falls back to the JIT, says so once and is not retried;
and the module's key follows the sources."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_smpc.errors import DrakeSmpcWarning
from drake_smpc.systems import kernel_cache, kernels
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
    # not silently 0.6 s slower at every start.
    assert kernels.kernel_form() == "aot"
    assert isinstance(law.evaluate_law, kernels.CompiledKernel)
    compiled = type(kernels.unchecked(law.evaluate_law)).__name__
    assert compiled == "builtin_function_or_method"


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


@pytest.mark.parametrize(
    "scenario, controller", [("disturbance", "sm-atmpc"), ("nominal", "annc")]
)
def test_a_run_is_the_same_bit_for_bit_and_imports_no_numba_nor_scipy(
    tmp_path, imported_modules, scenario, controller
):
    # The whole law (or ANNC's), the MPC's rows and the solver's rows, on a
    # short run; the compiled form's process loads neither numba nor SciPy.
    def simulate(form: str, *options: str) -> subprocess.CompletedProcess:
        return _run(
            [sys.executable, *options, "-m", "drake_smpc", "simulate",
             "--scenario", scenario, "--controller", controller,
             "--duration", "1.0", "--quiet", "--no-figures",
             "--out", str(tmp_path / form)],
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


def test_a_compiled_kernel_refuses_what_its_code_would_misread():
    matrix = np.arange(9.0).reshape(3, 3)
    ones = np.ones(3)
    with pytest.raises(TypeError, match="argument 1 must be a C-contiguous"):
        law._multiply(matrix.T, ones)  # a transposed view
    with pytest.raises(TypeError, match="float64 array of 1 .*int64"):
        law.near_limit_share(np.array([0, 0]), np.array([1.0, 1.0]), 0.25)
    with pytest.raises(TypeError, match="got list"):
        law.all_finite([1.0, 2.0])
    with pytest.raises(TypeError, match="takes 2 arguments, got 1"):
        law._multiply(matrix)
    with pytest.raises(TypeError, match="argument 3 must be a number, got str"):
        law.near_limit_share(ones, ones, "0.25")
    with pytest.raises(TypeError, match="argument 3 must be an integer"):
        rows._rate_row_bounds(ones, ones, 2.7)
    with pytest.raises(TypeError, match="argument 9 must be a bool, got None"):
        rows._rate_steps(ones, ones, ones, ones, ones, 1.0, 2.0, 0.5, None)
    read_only = np.zeros(3)
    read_only.flags.writeable = False
    with pytest.raises(TypeError, match="argument 6 must be a writable"):
        law.allocate_torque(ones, ones, np.eye(3), -ones, ones, read_only)
    law.allocate_torque(read_only, ones, np.eye(3), -ones, ones, np.zeros(3))
    assert np.array_equal(law._multiply(matrix, ones), matrix @ ones)


def test_the_rate_rows_take_any_array():
    # A column of a (2n, T) log is strided: the public function copies it.
    from drake_smpc.config.mpc import SlidingModeMpcParams

    params = SlidingModeMpcParams(
        input_rate_limit=100.0, input_rate_limit_band_rad_s=0.1
    )
    log = np.zeros((6, 4))
    log[:, 2] = [0.1, 0.2, 1.3, 1.4, 0.0, 0.0]
    tightened = (-np.full(6, 1.45), np.full(6, 1.45))
    braking = ([0.05, 0.05, 0.05], [0.1, 0.1, 0.1])
    strided = rows.input_rate_steps(params, log[:, 2], tightened, *braking)
    copied = rows.input_rate_steps(
        params, log[:, 2].copy(), tightened, *map(np.array, braking)
    )
    assert np.array_equal(strided, copied)


def test_a_module_that_cannot_be_built_falls_back_once(tmp_path, monkeypatch):
    module = "drake_smpc_kernels_x"
    attempts = []

    def failing_build(folder: Path, name: str) -> tuple[str, bool]:
        attempts.append(name)
        return "error: command 'gcc' failed: No such file or directory", True

    monkeypatch.setattr(kernel_cache, "_build", failing_build)
    with pytest.warns(DrakeSmpcWarning, match="could not be built: .*'gcc'"):
        assert kernel_cache._build_once(tmp_path, module, "x", ".so") is None
    assert "gcc" in (tmp_path / f"{module}.failed").read_text()
    # The next process does not retry, and says why again.
    with pytest.warns(DrakeSmpcWarning, match="'gcc'.*DRAKE_SMPC_KERNELS=jit"):
        assert kernel_cache._build_once(tmp_path, module, "x", ".so") is None
    assert attempts == [module]


def test_a_build_that_timed_out_is_tried_again(tmp_path, monkeypatch):
    monkeypatch.setattr(kernel_cache, "_build", lambda *_: ("no module", False))
    for _ in range(2):
        with pytest.warns(DrakeSmpcWarning, match="retried next time"):
            kernel_cache._build_once(tmp_path, "drake_smpc_kernels_t", "t", "")
    assert not list(tmp_path.glob("*.failed"))


def test_the_builder_runs_this_package_without_the_callers_numba_settings(
    monkeypatch, tmp_path
):
    seen = {}

    def run(command, env, **_):
        seen.update(command=command, env=env)
        return subprocess.CompletedProcess(command, 1, "", "Traceback\nE: x\n"
                                           "ValueError: bad\nDuring: typing")

    monkeypatch.setattr(kernel_cache.subprocess, "run", run)
    monkeypatch.setenv("NUMBA_DISABLE_JIT", "1")
    monkeypatch.setenv("PYTHONPATH", "/elsewhere")
    reason, lasting = kernel_cache._build(tmp_path, "drake_smpc_kernels_z")
    assert (reason, lasting) == ("ValueError: bad", True)
    assert seen["command"][1] == "-P"  # not the working folder's package
    root = str(Path(kernel_cache.__file__).resolve().parents[2])
    assert seen["env"]["PYTHONPATH"].split(os.pathsep) == [root, "/elsewhere"]
    assert seen["env"][kernels.FORM_VARIABLE] == "jit"
    assert not [key for key in seen["env"] if key.startswith("NUMBA_")]


def test_a_module_another_process_built_is_taken_as_it_is(
    tmp_path, monkeypatch
):
    monkeypatch.setattr(kernel_cache, "_build", pytest.fail)
    built = tmp_path / "drake_smpc_kernels_y.so"
    built.write_bytes(b"")
    name = "drake_smpc_kernels_y"
    assert kernel_cache._build_once(tmp_path, name, "y", ".so") == built


def test_the_key_follows_every_source_of_the_module(tmp_path):
    for source in kernel_cache.KEY_SOURCES:
        (tmp_path / source).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(SYSTEMS / source, tmp_path / source)
    key = kernel_cache.source_key(tmp_path)
    assert key == kernel_cache.source_key(SYSTEMS) == kernel_cache.source_key()
    for source in kernel_cache.KEY_SOURCES:
        text = (tmp_path / source).read_text()
        (tmp_path / source).write_text(text + "\n")
        assert kernel_cache.source_key(tmp_path) != key, source
        (tmp_path / source).write_text(text)


def test_the_form_asked_for(monkeypatch):
    monkeypatch.setenv(kernels.FORM_VARIABLE, "llvm")
    with pytest.warns(DrakeSmpcWarning, match="DRAKE_SMPC_KERNELS='llvm'"):
        assert kernels.requested_form() == "aot"
    monkeypatch.setenv(kernels.FORM_VARIABLE, " JIT ")
    assert kernels.requested_form() == "jit"
    monkeypatch.delenv(kernels.FORM_VARIABLE)
    monkeypatch.setenv("NUMBA_DISABLE_JIT", "1")  # Python, for a debugger
    assert kernels.requested_form() == "jit"


def test_two_kernels_of_one_compiled_name_are_refused():
    def first():
        pass

    def second():
        pass

    first.__module__ = second.__module__ = "drake_smpc.systems.made_up"
    second.__qualname__ = "other.first"
    second.__name__ = "first"
    try:
        with pytest.raises(RuntimeError, match="not in the compiled module"):
            kernels.kernel("void()")(first)
        with pytest.raises(RuntimeError, match="the same compiled name"):
            kernels.kernel("void()")(second)
    finally:
        kernels.DECLARED.pop("made_up_first", None)


def test_one_environment_has_one_key_whatever_its_interpreter_is_called():
    folder = Path(sys.executable).parent
    keys = set()
    for name in ("python", "python3", f"python3.{sys.version_info.minor}"):
        if (folder / name).exists():
            keys.add(subprocess.run(
                [str(folder / name), "-c", "from drake_smpc.systems import "
                 "kernel_cache; print(kernel_cache.environment_key())"],
                capture_output=True, text=True, check=True,
            ).stdout.strip())  # fmt: skip
    assert len(keys) == 1


def test_sources_edited_after_the_module_was_loaded_are_refused(monkeypatch):
    monkeypatch.setattr(kernel_cache, "source_key", lambda: "edited")
    with pytest.raises(RuntimeError, match="changed after this process"):
        kernels._require_loaded_sources(
            "drake_smpc.systems.edited_later", kernels.compiled_module()
        )
