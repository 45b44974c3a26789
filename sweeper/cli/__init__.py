"""The `sweeper` command line: validate, submit, resume, autotune, explain, status, studies,
results, report, video, dashboard.

The commands that run a study's trainings are in `sweeper.cli.run`, those that read a stored
study in `sweeper.cli.read`, what they share in `sweeper.cli.common`; the app below lists them
all, in the order `sweeper --help` shows them.
"""

from __future__ import annotations

import typer

from sweeper.cli import read, run

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Reward-design sweeps for biomechanical user models.",
)
COMMANDS = (
    run.validate,
    run.submit,
    run.resume,
    run.autotune,
    read.explain,
    read.studies,
    read.status,
    run.cancel,
    read.results_cmd,  # `results`: the name of the module it reads
    read.report,
    read.video,
    read.dashboard,
)
for command in COMMANDS:
    app.command(name=command.__name__.removesuffix("_cmd"))(command)

__all__ = ["app"]
