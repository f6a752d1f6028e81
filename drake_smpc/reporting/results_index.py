"""``index.md`` of ``drake-smpc results``: every study's file and the
command that reproduces it."""

from __future__ import annotations

import datetime


def results_index(
    rows: list[tuple[str, str, str]], command: str, commit: str
) -> str:
    """The index's Markdown: one (what, file, command) row per study,
    headed by the command that wrote them, the time and the commit."""
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Results",
        "",
        f"Written by `{command}` on "
        f"{when}, commit {commit}. Each file says the command that "
        "reproduces it.",
        "",
        "| result | file | command |",
        "|---|---|---|",
        *(f"| {what} | [{path}]({path}) | {how} |" for what, path, how in rows),
        "",
        # The documentation site's table of contents for these pages.
        "```{toctree}",
        ":hidden:",
        "",
        *(path.removesuffix(".md") for _, path, _ in rows),
        "```",
    ]
    return "\n".join(lines) + "\n"
