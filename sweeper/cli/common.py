"""What the commands share: the consoles, the storage and stale-lease options, the one-line
error exit and the progress bar on stderr."""

from __future__ import annotations

from typing import Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from sweeper.spec import DEFAULT_STORAGE
from sweeper.study.lease import DEFAULT_STALE_AFTER_S
from sweeper.study.store import redact

console = Console()
err = Console(stderr=True)
StorageOpt = typer.Option(
    DEFAULT_STORAGE, "--storage", envvar="SWEEPER_STORAGE", help="Optuna RDB storage URL."
)
StaleOpt = typer.Option(
    DEFAULT_STALE_AFTER_S,
    "--stale-after",
    min=1,
    help="Take over (fail, re-enqueue) trials whose heartbeat is older than SECONDS (give "
    "every driver of a study the same value).",
)


def fail(exc: Exception) -> NoReturn:
    """Print the error as one line on stderr (credentials redacted) and exit with code 2."""
    # escaped: a message's own brackets ("[forward, left, up]") are text, not rich markup
    err.print(f"[red]error:[/red] {escape(redact(str(exc)))}", highlight=False, soft_wrap=True)
    raise typer.Exit(2)


def progress_bar(description: str, unit: str, *columns: Any) -> Any:
    """A rich progress bar on stderr: description, bar, "done/total unit", `columns`."""
    from rich.progress import BarColumn, Progress, TextColumn

    done = TextColumn("{task.completed}/{task.total} " + unit)
    return Progress(TextColumn(description), BarColumn(), done, *columns, console=err)
