"""Text reports: a run's summary lines, the comparison's tables and the mode
table.
"""

from __future__ import annotations

from typing import Any


def _joints(values: list[float] | None, digits: str) -> str:
    if values is None:
        return "–"
    return " / ".join(format(value, digits) for value in values)


def _value(value: Any, digits: str, scale: float = 1.0) -> str:
    return "–" if value is None else format(value * scale, digits)


def table_rows(metrics: dict[str, dict[str, Any]]) -> list[str]:
    """The Table-1 analogue for one scenario, as Markdown rows."""
    header = (
        "| controller | settling time [s] | RMSE [rad] | RMSE t≥2 s [rad] "
        "| max \\|e\\| t≥2 s [rad] | IAE [rad·s] | max \\|τ\\| [N·m] "
        "| torque variation [N·m] | q / q̇ violation | MPC solve median [µs] "
        "| NN nodes F / B | real-time | status |"
    )
    rows = [header, "|" + "---|" * 13]
    for name, m in metrics.items():
        solve = m["mpc_solve_time_s"]
        nodes = m["nn_nodes"]
        node_text = (
            "–"
            if nodes is None
            else f"{nodes['f']} / {'–' if nodes['b'] is None else nodes['b']}"
        )
        rows.append(
            f"| {name} | {_joints(m['settling_time_s'], '.2f')} "
            f"| {_joints(m['rmse_rad'], '.1e')} "
            f"| {_joints(m['rmse_steady_rad'], '.1e')} "
            f"| {_joints(m['max_abs_error_steady_rad'], '.1e')} "
            f"| {_joints(m['iae_rad_s'], '.3f')} "
            f"| {_joints(m['max_abs_torque_nm'], '.1f')} "
            f"| {_joints(m['torque_total_variation_nm'], '.0f')} "
            f"| {m['max_position_violation_rad']:.3g} / "
            f"{m['max_velocity_violation_rad_s']:.3g} "
            f"| {_value(solve and solve['median'], '.0f', 1e6)} "
            f"| {node_text} | {m['realtime_factor']:.1f}× "
            f"| {run_status(m)} |"
        )
    return rows


def run_status(metrics: dict[str, Any]) -> str:
    """"ok", or "DIVERGED at 3.20 s" (a diverged run has no settling
    figure, and its other figures cover only the time before it)."""
    if metrics.get("status", "ok") == "ok":
        return "ok"
    return f"DIVERGED at {metrics['diverged_at_s']:.2f} s"


def diverged_line(metrics: list[dict[str, Any]]) -> str | None:
    """"3 of 7 runs diverged: sm-atmpc on nominal at 3.20 s, ..." (None
    when every run finished)."""
    diverged = [m for m in metrics if m.get("status", "ok") != "ok"]
    if not diverged:
        return None
    names = ", ".join(
        f"{m['controller']} on {m['scenario']} at {m['diverged_at_s']:.2f} s"
        for m in diverged
    )
    return f"{len(diverged)} of {len(metrics)} runs diverged: {names}"


def joint_header(metrics: dict[str, dict[str, Any]]) -> str:
    """Which joint each per-joint value belongs to ("joint 2 / joint 4 /
    joint 6")."""
    first = next(iter(metrics.values()))
    names = first.get("joints") or []
    return "Per-joint values: " + " / ".join(names) + "."


def terminal_rows(metrics: dict[str, dict[str, Any]]) -> list[str]:
    """The same table for a terminal: the joint header, no Markdown
    escapes."""
    rows = [row.replace("\\|", "|") for row in table_rows(metrics)]
    return [joint_header(metrics), *rows]


def markdown_report(
    metrics: dict[str, dict[str, dict[str, Any]]], command: str
) -> str:
    """comparison.md: one table per scenario, with the command that made it."""
    lines = [
        "# Controller comparison (the paper's Table 1)",
        "",
        f"Produced by `{command}`. Settling = last time |q − q_d| > 0.01 "
        "rad; “–” = not applicable.",
    ]
    for scenario, by_controller in metrics.items():
        lines += ["", f"## Scenario `{scenario}`", ""]
        lines += [joint_header(by_controller), ""]
        lines += table_rows(by_controller)
    closing = diverged_line(
        [m for by in metrics.values() for m in by.values()]
    )
    if closing is not None:
        lines += ["", f"**{closing}.**"]
    return "\n".join(lines) + "\n"


def _or_na(value: Any) -> str:
    return "n/a" if value is None else str(value)


def _fraction(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.1%}"


def _nodes(nodes: dict[str, int | None] | None) -> str:
    if nodes is None:
        return "n/a"
    return f"{_or_na(nodes['f'])} / {_or_na(nodes['b'])}"


def run_summary_lines(metrics: dict[str, Any]) -> list[str]:
    def joints(values: list[float] | None, digits: str) -> str:
        if values is None:
            return "n/a"
        return "  ".join(format(v, digits) for v in values)

    def violation(value: float | None, unit: str) -> str:
        return "n/a" if value is None else f"{value:.3g} {unit}"

    rows = [
        (
            "controller / scenario",
            f"{metrics['controller']} / {metrics['scenario']}",
        ),
        ("status", run_status(metrics)),
        ("settling time [s]", joints(metrics["settling_time_s"], "8.2f")),
        ("RMSE t≥2 s [rad]", joints(metrics["rmse_steady_rad"], "8.1e")),
        (
            "max |e| t≥2 s [rad]",
            joints(metrics["max_abs_error_steady_rad"], "8.1e"),
        ),
        ("max |τ| [N·m]", joints(metrics["max_abs_torque_nm"], "8.1f")),
        (
            "limit violation q / q̇",
            f"{violation(metrics['max_position_violation_rad'], 'rad')} / "
            f"{violation(metrics['max_velocity_violation_rad_s'], 'rad/s')}",
        ),
        ("tube violation", _fraction(metrics["tube_violation_fraction"])),
        ("MPC failures", _or_na(metrics.get("mpc_failures"))),
        ("MPC backup solves", _or_na(metrics.get("mpc_backup_solves"))),
        ("NN nodes F / B", _nodes(metrics.get("nn_nodes"))),
        ("real-time factor", f"{metrics['realtime_factor']:.1f}x"),
    ]
    if metrics.get("mpc_solve_time_s"):
        times = metrics["mpc_solve_time_s"]
        rows.insert(
            -1,
            (
                "MPC solve median / p99",
                f"{times['median'] * 1e6:.0f} / {times['p99'] * 1e6:.0f} µs",
            ),
        )
    width = max(len(label) for label, _ in rows)
    return [f"{label:<{width}}  {value}" for label, value in rows]


def mode_table_lines(
    time_s: float, modes: list[dict[str, Any]], limit: int, band_rad_s: float
) -> list[str]:
    """One time's modes: the least damped oscillatory mode below
    ``band_rad_s`` and the fastest mode first, then the rest by damping
    ratio."""
    oscillatory = [
        mode
        for mode in modes
        if mode["oscillatory"] and mode["magnitude"] < band_rad_s
    ]
    first = []
    if oscillatory:
        first.append(min(oscillatory, key=lambda m: m["damping_ratio"]))
    if modes:
        fastest = max(modes, key=lambda m: m["magnitude"])
        if fastest not in first:
            first.append(fastest)
    rest = sorted(
        (mode for mode in modes if mode not in first),
        key=lambda m: m["damping_ratio"],
    )
    rows = (first + rest)[:limit]
    lines = [
        f"t = {time_s:g} s: {len(modes)} modes, {len(oscillatory)} "
        f"oscillatory below {band_rad_s:g} rad/s"
        + (
            f"; least damped ζ = {first[0]['damping_ratio']:.3f}"
            if oscillatory
            else ""
        ),
        f"  {'|λ| [1/s]':>10} {'ζ':>7} {'f [Hz]':>8} {'RK3 h ≤ [ms]':>13}"
        "  states",
    ]
    for mode in rows:
        lines.append(
            f"  {mode['magnitude']:10.3g} {mode['damping_ratio']:7.3f} "
            f"{mode['frequency_hz']:8.3g} "
            f"{1e3 * mode['rk3_step_bound_s']:13.3g}  "
            + "; ".join(mode["states"])
        )
    if len(modes) > len(rows):
        lines.append(f"  ... {len(modes) - len(rows)} more in the JSON file")
    return lines


def scenario_table(
    metrics: dict[str, dict[str, Any]],
    command: str,
    title: str = "SM-ATMPC on every named scenario",
) -> str:
    """SM-ATMPC on every named scenario (docs/results/scenarios.md), as
    a Markdown document: {scenario: metrics} → one row each."""
    lines = [
        f"# {title}",
        "",
        f"Produced by {command}. Per-joint values are joint by joint.",
        "",
        "| scenario | joints | settling time [s] | steady RMSE [rad] "
        "| q / q̇ violation | MPC fallbacks | integrator steps | status |",
        "|" + "---|" * 8,
    ]
    for name, m in metrics.items():
        lines.append(
            f"| {name} | {len(m['joints'])} "
            f"| {_joints(m['settling_time_s'], '.2f')} "
            f"| {_joints(m['rmse_steady_rad'], '.1e')} "
            f"| {m['max_position_violation_rad']:.3g} / "
            f"{m['max_velocity_violation_rad_s']:.3g} "
            f"| {_or_na(m['mpc_failures'])} | {m['integrator_steps']} "
            f"| {m['status']} |"
        )
    return "\n".join(lines) + "\n"


def _quantile_text(quantiles: dict[str, float] | None, digits: str) -> str:
    if quantiles is None:
        return "–"
    return " / ".join(format(value, digits) for value in quantiles.values())


def summary_markdown(
    summary: dict[str, Any], command: str, drawn_quantities: tuple[str, ...]
) -> str:
    """A sweep's ``summary.md``: per-controller rates and quantiles, then
    the settling time's correlation with each of ``drawn_quantities``."""
    lines = [
        "# Monte Carlo sweep",
        "",
        f"Produced by `{command}`. Settling time and steady RMSE are the",
        "worst joint's; quantiles over the runs (p05 / p50 / p95 / max).",
        "",
        "| controller | runs | settle ≤ 2 s | limits kept | tube kept "
        "| diverged | settling time [s] | steady RMSE [rad] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for controller, entry in summary.items():
        tube = entry["tube_kept"]
        settling = entry["settling_time_s"]
        rmse = entry["rmse_steady_rad"]
        lines.append(
            f"| {controller} | {entry['runs']} "
            f"| {entry['settled_by_2s']:.0%} | {entry['limits_kept']:.0%} "
            f"| {'–' if tube is None else f'{tube:.0%}'} "
            f"| {entry['diverged']} "
            f"| {_quantile_text(settling, '.2f')} "
            f"| {_quantile_text(rmse, '.1e')} |"
        )
    lines += [
        "",
        "What the worst settling time depends on: Pearson's r with each drawn",
        "quantity (– where it was not drawn), which joint settles last",
        "(joint: count), and the runs that",
        "exceed the velocity limit.",
        "",
        "| controller | "
        + " | ".join(f"r({name})" for name in drawn_quantities)
        + " | last to settle | q̇ limit exceeded (max) |",
        "|---|" + "---|" * (len(drawn_quantities) + 2),
    ]
    for controller, entry in summary.items():
        found = entry["sensitivity"]
        if found is None:
            continue
        correlations = " | ".join(
            "–" if r is None else f"{r:+.2f}"
            for r in found["settling_correlation"].values()
        )
        slowest = ", ".join(
            f"{joint}: {count}"
            for joint, count in found["slowest_joint_counts"].items()
        )
        lines.append(
            f"| {controller} | {correlations} | {slowest} "
            f"| {found['velocity_limit_exceeded_runs']} "
            f"({found['max_velocity_violation_rad_s']:.3f} rad/s) |"
        )
    return "\n".join(lines) + "\n"
