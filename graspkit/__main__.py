"""``python -m graspkit`` = the ``graspkit`` command."""

from .cli import app

app(prog_name="graspkit")
