"""Monte Carlo sweeps on Dask: same results as serial, resumable."""

import json
import os
import signal
import stat

import numpy as np
import pytest
from dask.distributed import LocalCluster

from drake_smpc.cli import main
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario
from drake_smpc.config.scenario import Sinusoid
from drake_smpc.errors import ConfigError
from drake_smpc.reporting.tables import summary_markdown
from drake_smpc.studies.sweep.draws import load_draw_model
from drake_smpc.studies.sweep.run import (
    _closed_loop,
    _drawn_scenario,
    load_records,
    result_path,
    run_one,
    run_sweep,
)
from drake_smpc.studies.sweep.specs import DRAWN_QUANTITIES, draw_runs
from drake_smpc.studies.sweep.summary import (
    comparable,
    sensitivity,
    summarize,
)

DURATION_S = 0.3


@pytest.fixture(scope="module")
def scheduler():
    cluster = LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
    )
    yield cluster.scheduler_address
    cluster.close()


def _specs(runs=4, controllers=("sm-atmpc",)):
    return draw_runs(
        "noise",
        runs,
        seed=3,
        controllers=list(controllers),
        duration_s=DURATION_S,
    )


def test_each_run_is_fixed_by_seed_and_index():
    few, many = _specs(2), _specs(5)
    assert few == many[:2]
    assert draw_runs("noise", 2, 4, ["sm-atmpc"], duration_s=DURATION_S) != few
    masses = [spec.draw.plant.mass_scale for spec in many]
    assert all(0.7 <= m <= 1.3 for m in masses) and len(set(masses)) == 5
    paired = _specs(1, ("sm-atmpc", "pd"))
    assert paired[0].draw == paired[1].draw


def test_mass_only_model_varies_only_the_masses():
    specs = draw_runs(
        "nominal",
        3,
        0,
        ["sm-atmpc"],
        load_draw_model("mass"),
        duration_s=DURATION_S,
    )
    nominal = load_scenario("nominal")
    plants = [s.draw.plant for s in specs]
    assert all(p.payload_kg == 0.0 and p.damping_scale == 1.0 for p in plants)
    assert all(s.draw.initial_offset == nominal.initial_offset for s in specs)
    assert all(s.draw.reference is None for s in specs)
    assert len({p.mass_scale for p in plants}) == 3


def test_the_shipped_yaml_models_draw_what_the_hard_coded_ones_drew():
    """full.yaml and mass.yaml replaced two hard-coded models; run i of an
    old sweep must stay run i (values printed by the hard-coded models of
    main at 67d8ef5)."""
    full = draw_runs("noise", 2, 3, ["sm-atmpc"])[1].draw
    assert (full.plant.mass_scale, full.plant.payload_kg) == (
        0.8519518467101588,
        0.8143943825639897,
    )
    assert full.plant.damping_scale == 0.8413675820391235
    assert full.initial_offset == [
        -0.021766387800396858,
        0.011628406134773506,
        0.12196253735309706,
    ]
    assert full.seed == 356624384
    mass = draw_runs("nominal", 2, 0, ["sm-atmpc"], load_draw_model("mass"))
    assert (mass[1].draw.plant.mass_scale, mass[1].draw.seed) == (
        1.2338432747668806,
        491113666,
    )


USER_DRAW_MODEL = """
mass_scale: !Gaussian {mean: 1.0, stddev: 0.0}
payload_kg: !UniformDiscrete {values: [0.5, 1.5]}
damping_scale: 1.0
initial_offset_rad: !Uniform {min: -0.2, max: 0.2}
gravity_compensation: !Deterministic {value: 0.85}
reference:
  frequency_hz: !UniformDiscrete {values: [0.4]}
  peak_speed_ratio: !Uniform {min: 1.2, max: 1.3}
"""


def test_a_users_yaml_draw_model_draws_arms_and_references(tmp_path):
    path = tmp_path / "my_draws.yaml"
    path.write_text(USER_DRAW_MODEL)
    specs = draw_runs("nominal", 6, 1, ["sm-atmpc"], load_draw_model(str(path)))
    assert {s.draw.plant.mass_scale for s in specs} == {1.0}
    assert {s.draw.plant.payload_kg for s in specs} == {0.5, 1.5}
    assert {s.draw.plant.gravity_compensation for s in specs} == {0.85}
    for spec in specs:
        reference = spec.draw.reference
        assert isinstance(reference, Sinusoid)
        assert reference.frequency_hz == 0.4
        peak_speed = np.asarray(reference.amplitude) * 2 * np.pi * 0.4
        assert np.all((peak_speed >= 1.2 * 1.5) & (peak_speed <= 1.3 * 1.5))
        # q(0) is held 0.07 rad inside the position limits.
        start = reference.start() + np.asarray(spec.draw.initial_offset)
        assert np.all(np.abs(start) <= np.array([1.5, 2.0, 2.0]) - 0.07 + 1e-12)
        assert np.all(np.abs(spec.draw.initial_offset) <= 0.2 + 1e-12)


def test_a_drawn_reference_is_the_runs_reference(tmp_path):
    """run_one builds the drawn reference into the loop: its metrics equal
    a fresh simulate of the drawn scenario, and the reference (peak speed
    ≥ 120 % of the limit) is recorded as outside the limits."""
    path = tmp_path / "my_draws.yaml"
    path.write_text(USER_DRAW_MODEL)
    (spec,) = draw_runs(
        "nominal", 1, 2, ["sm-atmpc"], load_draw_model(str(path)), 0.5
    )
    record = run_one(spec)
    scenario = _drawn_scenario(spec)
    assert scenario.reference == spec.draw.reference
    assert scenario.plant.gravity_compensation == 0.85
    fresh = simulate(scenario, duration_s=0.5, controller="sm-atmpc")
    assert comparable(record["metrics"]) == comparable(fresh.metrics)
    assert record["metrics"]["reference_outside_limits_s"] > 0.0


@pytest.mark.parametrize(
    "text, message",
    [
        ("payload_kg: !Uniform {min: -1.0, max: 1.0}", "'payload_kg' may draw"),
        ("mass_scale: !Gaussian {mean: 1, stddev: 0.1}", "'mass_scale' may"),
        ("mass_scale: !Beta {a: 1}", "unknown type tag !Beta"),
        ("masses: 1.0", "unknown field 'masses'"),
        ("reference: {frequency_hz: 0.0}", "'reference.frequency_hz' may"),
        ("damping_scale: !UniformDiscrete {values: []}", "no values"),
    ],
)
def test_a_bad_draw_model_names_its_field(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text + "\n")
    with pytest.raises(ConfigError, match=message):
        load_draw_model(str(path))


def test_an_unknown_draw_model_lists_the_known_ones():
    with pytest.raises(ConfigError, match="known: full, mass, reference"):
        load_draw_model("fulll")


def test_a_reused_diagram_gives_exactly_a_freshly_built_runs_metrics():
    """run_one builds (scenario, controller) once per process and sets
    each draw on a fresh Context: the metrics equal those of a loop built
    for the drawn scenario alone, bit for bit (and a drawn arm equals a
    rewritten URDF's: test_plant)."""
    specs = _specs(3, ("sm-atmpc", "pd"))
    plants = [s.draw.plant for s in specs]
    full = [p for p in plants if p.payload_kg > 0 and p.mass_scale != 1.0]
    assert full, "the draws should vary mass and payload"
    _closed_loop.cache_clear()
    records = [run_one(spec) for spec in specs]
    assert _closed_loop.cache_info().misses == 2  # one build a controller
    for spec, record in zip(specs, records, strict=True):
        scenario = _drawn_scenario(spec)
        fresh = simulate(
            scenario, duration_s=spec.duration_s, controller=spec.controller
        )
        assert comparable(record["metrics"]) == comparable(fresh.metrics)


def test_cluster_gives_exactly_the_serial_metrics(tmp_path, scheduler):
    specs = _specs()
    computed = run_sweep(specs, tmp_path, scheduler=scheduler)
    assert sorted(computed) == sorted(spec.name for spec in specs)
    for spec in specs:
        distributed = json.loads(result_path(tmp_path, spec).read_text())
        serial = run_one(spec)
        assert comparable(distributed["metrics"]) == comparable(
            serial["metrics"]
        )
        assert distributed["run"]["index"] == spec.index


def test_interrupted_sweep_resumes_without_recomputing(tmp_path, scheduler):
    specs = _specs()
    finished = []

    def stop_after_two(spec):
        finished.append(spec.name)
        if len(finished) == 2:
            raise KeyboardInterrupt  # as if the user hit Ctrl-C

    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            specs, tmp_path, scheduler=scheduler, on_result=stop_after_two
        )
    written = {
        spec.name: result_path(tmp_path, spec).stat().st_mtime_ns
        for spec in specs
        if result_path(tmp_path, spec).exists()
    }
    assert set(written) == set(finished)
    computed = run_sweep(specs, tmp_path, scheduler=scheduler)
    assert sorted(computed + finished) == sorted(s.name for s in specs)
    for name, mtime in written.items():
        spec = next(s for s in specs if s.name == name)
        assert result_path(tmp_path, spec).stat().st_mtime_ns == mtime
    files = sorted(p.name for p in (tmp_path / "runs" / "sm-atmpc").iterdir())
    assert files == [f"run-{i:04d}.json" for i in range(4)]


def test_a_worker_killed_mid_sweep_loses_and_repeats_nothing(tmp_path):
    """SIGKILL one of two worker processes after the first result: Dask
    reschedules its runs, every run ends with exactly one record, and a
    rerun computes nothing."""
    from dask.distributed import Client

    cluster = LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
    )
    try:
        with Client(cluster.scheduler_address) as client:
            pids = sorted(client.run(os.getpid).values())
        specs = _specs(6)
        killed = []

        def kill_a_worker(spec):
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(spec.name)

        computed = run_sweep(
            specs,
            tmp_path,
            scheduler=cluster.scheduler_address,
            on_result=kill_a_worker,
        )
        assert killed
        assert sorted(computed) == sorted(spec.name for spec in specs)
        files = sorted((tmp_path / "runs" / "sm-atmpc").iterdir())
        assert [p.name for p in files] == [
            f"run-{i:04d}.json" for i in range(6)
        ]
        for spec in specs:
            record = json.loads(result_path(tmp_path, spec).read_text())
            assert record["run"]["index"] == spec.index
            assert record["metrics"]["status"] == "ok"
        assert (
            run_sweep(specs, tmp_path, scheduler=cluster.scheduler_address)
            == []
        )
    finally:
        cluster.close()


def test_sweep_records_have_the_usual_permissions(tmp_path, scheduler):
    specs = _specs(1)
    run_sweep(specs, tmp_path, scheduler=scheduler)
    umask = os.umask(0)
    os.umask(umask)
    mode = stat.S_IMODE(result_path(tmp_path, specs[0]).stat().st_mode)
    assert mode == 0o666 & ~umask
    assert not list((tmp_path / "runs" / "sm-atmpc").glob(".tmp-*"))


def test_summary_counts():
    records = [run_one(spec) for spec in _specs(2)]
    summary = summarize(records)["sm-atmpc"]
    assert summary["runs"] == 2
    # 0.3 s runs cannot settle; the summary must not count them as settled.
    assert summary["settled_by_2s"] == 0.0
    assert set(summary["settling_time_s"]) == {"p05", "p50", "p95", "max"}


def _record(mass_scale, payload_kg, settling, violation):
    return {
        "run": {
            "controller": "sm-atmpc",
            "draw": {
                "plant": {
                    "mass_scale": mass_scale,
                    "payload_kg": payload_kg,
                    "damping_scale": 1.0,
                    "gravity_compensation": 0.9,
                }
            },
        },
        "metrics": {
            "settling_time_s": settling,
            "max_velocity_violation_rad_s": violation,
            "joints": ["joint 2", "joint 4", "joint 6"],
        },
    }


def test_sensitivity_finds_what_the_settling_time_follows():
    # The worst settling time is 2 × mass scale (r = +1); the payload runs
    # against it (r = −1); friction was not drawn (None).
    masses = [0.8, 1.0, 1.1, 1.3]
    records = [
        _record(m, 2.0 - m, [2.0 * m, 0.5, 0.1], 0.1 if m > 1.2 else 0.0)
        for m in masses
    ]
    records[1]["metrics"]["settling_time_s"] = [0.2, 2.0, 0.1]
    found = sensitivity(records)["sm-atmpc"]
    correlation = found["settling_correlation"]
    assert correlation["mass_scale"] == pytest.approx(1.0)
    assert correlation["payload_kg"] == pytest.approx(-1.0)
    assert correlation["damping_scale"] is None
    assert found["slowest_joint_counts"] == {"joint 2": 3, "joint 4": 1}
    assert found["velocity_limit_exceeded_runs"] == 1
    assert found["max_velocity_violation_rad_s"] == pytest.approx(0.1)


def test_summary_markdown_has_the_sensitivity_table():
    records = [run_one(spec) for spec in _specs(3)]
    text = summary_markdown(
        summarize(records), "drake-smpc sweep ...", DRAWN_QUANTITIES
    )
    assert "r(mass_scale)" in text
    rows = [line for line in text.splitlines() if "| sm-atmpc |" in line]
    # One row in the main table, one in the sensitivity table: controller,
    # four correlations, last joint, velocity-limit runs.
    assert len(rows) == 2
    assert rows[1].count("|") == 8


def test_sweep_command_writes_summary_and_resumes(tmp_path, capsys):
    out = tmp_path / "sweep"
    arguments = [
        "sweep",
        "--runs",
        "2",
        "--duration",
        str(DURATION_S),
        "--controller",
        "sm-atmpc,pd",
        "--scenario",
        "nominal",
        "--out",
        str(out),
        "--quiet",
    ]
    assert main(arguments) == 0
    for name in (
        "summary.json",
        "summary.md",
        "sweep.json",
        "distributions.png",
        "distributions.svg",
    ):
        assert (out / name).exists(), name
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"sm-atmpc", "pd"}
    printed = capsys.readouterr()
    assert "computed 4 runs, reused 0" in printed.out
    # Where the runs went: said before they start, and recorded.
    assert "sweep: 4 runs on " in printed.err
    execution = json.loads((out / "sweep.json").read_text())["execution"]
    assert execution["runs"] == 4 and execution["workers"] >= 1
    assert main(arguments) == 0
    assert "computed 0 runs, reused 4" in capsys.readouterr().out
    assert main([*arguments, "--seed", "9"]) == 2
    assert "holds a sweep with seed = 0" in capsys.readouterr().err


def test_a_sweep_without_dask_writes_the_same_records(tmp_path, scheduler):
    """workers=0: the runs one after another in this process give the
    records a Dask sweep gives (each run is fixed by its spec)."""
    specs = draw_runs("nominal", 2, 5, ["pd"], duration_s=0.2)
    calls, executions = [], []
    assert run_sweep(
        specs,
        tmp_path / "serial",
        workers=0,
        progress=lambda done, total, name: calls.append(done),
        on_start=executions.append,
    ) == [spec.name for spec in specs]
    # The progress clock starts with the runs, not at the first result.
    assert calls == [0, 1, 2]
    assert executions == [{"kind": "in-process", "runs": 2, "workers": 1}]
    serial = load_records(tmp_path / "serial", specs)
    run_sweep(specs, tmp_path / "dask", scheduler=scheduler)
    distributed = load_records(tmp_path / "dask", specs)
    assert [comparable(r["metrics"]) for r in serial] == [
        comparable(r["metrics"]) for r in distributed
    ]
