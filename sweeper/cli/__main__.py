"""`python -m sweeper.cli`: the same command line as `sweeper`."""

from sweeper.cli import app

app()
