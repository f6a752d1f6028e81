"""drake-smpc bench runs and writes the documented keys (no timing asserts:
timing is the benchmark's business, not a test's)."""

import json

import pytest

from drake_smpc.cli import main
from drake_smpc.studies.bench.measure import mpc_update_latency

LATENCY_KEYS = {
    "median_s",
    "p99_s",
    "max_s",
    "osqp_solve_time_median_s",
    "osqp_setup_time_median_s",
    "osqp_iterations_median",
    "num_joints",
    "horizon_steps",
    "updates",
}


def test_mpc_latency_reports_its_case():
    result = mpc_update_latency("nominal", 8, updates=5)
    assert LATENCY_KEYS <= result.keys()
    assert (result["num_joints"], result["horizon_steps"]) == (3, 8)
    assert 0 < result["median_s"] <= result["p99_s"] <= result["max_s"]


@pytest.mark.slow
def test_bench_quick_writes_every_key(tmp_path, monkeypatch):
    import drake_smpc.studies.bench.report as bench

    # The real --quick takes ~1 minute; shrink its sizes for the test.
    original = bench.run_benchmark
    monkeypatch.setattr(
        bench,
        "run_benchmark",
        lambda quick: original(
            quick=True,
            updates=20,
            duration_s=0.3,
            repeats=20,
            sweep_runs=1,
            closed_loop_repeats=1,
            simulate_variants=("with_figure",),  # one process of three
            # In this process: the Dask cluster has its own tests
            # (tests/test_sweep.py), and two workers cost ~15 s of CPU.
            sweep_workers=0,
        ),
    )
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    for label in ("3_joints", "7_joints"):
        update = report["mpc_update"][label]
        assert LATENCY_KEYS <= update["in_place"].keys()
        assert LATENCY_KEYS <= update["rebuild"].keys()
        assert LATENCY_KEYS <= update["rebuild_program"].keys()
        assert update["rebuild_over_in_place"] > 0
        assert report["auxiliary_evaluation"][label]["median_s"] > 0
        loop = report["closed_loop"][label]
        assert loop["sm_atmpc"]["realtime_factor"] > 0
        assert loop["sm_atmpc"]["integrator_steps"] > 0
        assert loop["drake_inverse_dynamics_controller"]["wall_time_s"] > 0
        assert set(report["mpc_scaling_median_s"][label]) == {
            "N=5",
            "N=8",
            "N=20",
        }
        iterations = report["mpc_scaling_osqp_iterations_median"][label]
        assert set(iterations) == {"N=5", "N=8", "N=20"}
        assert all(count > 0 for count in iterations.values())
        setups = report["mpc_scaling_osqp_setup_time_median_s"][label]
        assert set(setups) == {"N=5", "N=8", "N=20"}
        assert all(setup > 0 for setup in setups.values())
        for entry in report["stiffness"][label]:
            mode = entry["limiting_mode"]
            assert 0 < entry["time_s"] <= 0.3
            assert mode["rk3_step_bound_s"] > 0 and mode["states"]
    assert report["mpc_update"]["7_joints"]["in_place"]["horizon_steps"] == 8
    scenarios = report["scenarios"]
    assert {"nominal", "disturbance", "noise", "seven-joint"} <= set(scenarios)
    # The sample-and-hold scenarios step at their 1 ms hold period, cut
    # into 4 equal steps ≤ 1/(λ_max (L_c + 2κ_p)) = 0.32 ms (the
    # identifier's fastest mode near the limits).
    assert scenarios["disturbance"]["integrator_steps"] == 4 * 300
    # The sampled form's cost beside the continuous one's: a step at every
    # 1 ms tick at least (0.3 s of the quick bench).
    servo = report["scenarios_servo"]
    assert set(servo) == {"nominal", "seven-joint"}
    assert all(entry["integrator_steps"] >= 300 for entry in servo.values())
    # The served controller's ticks (0.06 s: 60 ticks after the first),
    # its MPC solved at the tick or between ticks; only the latter has
    # work between them.
    served = report["served_ticks"]
    assert set(served) == {
        f"{name}/{when}"
        for name in ("nominal", "seven-joint")
        for when in ("at_tick", "between_ticks")
    }
    for key, entry in served.items():
        assert entry["ticks"] == 61, key
        assert 0 < entry["compute_p50_ms"] <= entry["compute_p99_ms"]
        assert entry["compute_p99_ms"] <= entry["compute_max_ms"]
        between = key.endswith("between_ticks")
        assert ("between_ticks_max_ms" in entry) == between, key
    for moment in ("start", "end"):
        speed = report[f"machine_speed_at_{moment}"]
        assert speed["plant_derivative_s"] > 0 < speed["numpy_expression_s"]
    command = report["simulate_command"]
    assert command["duration_s"] == 0.3
    entry = command["with_figure"]
    assert entry["process_wall_time_s"] > entry["simulation_wall_time_s"]
    assert report["probe_scale"] > 0
    sweep = report["sweep"]
    assert sweep["runs"] == 7 * sweep["runs_per_controller"] == 7
    assert sweep["wall_time_s"] > max(sweep["mean_run_wall_time_s"].values())
    schemes = report["integrators_3_joints"]
    assert {"runge_kutta3@0.0001", "implicit_euler@0.01", "radau3@0.01"} <= (
        schemes.keys()
    )
    for entry in schemes.values():
        assert entry["integrator_steps"] > 0
        assert len(entry["settling_time_s"]) == 3
