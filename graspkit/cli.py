"""The ``graspkit`` command (typer). Thin: every command calls one function of the library.

Errors a user can cause (:class:`graspkit.exceptions.GraspkitError`) are printed as one line on
stderr, ``<file>: <field path>: <problem>``, with exit status 2 and no traceback.
"""

from __future__ import annotations

import copy
import functools
import os
import sys
from enum import Enum
from pathlib import Path
from typing import List, Optional, Sequence

import typer
import typer.core

from .exceptions import ConfigError, GraspkitError, UnknownName
from .io.output import check_output, is_stdout, write_bytes, write_text
from .io.sanitize import one_line, terminal

class _OneLineErrorsGroup(typer.core.TyperGroup):
    """The ``graspkit`` group: a command-line usage error is formatted by :func:`_usage_error_one_line`.

    typer formats usage errors with ``typer.rich_utils`` (which imports rich: ~70 ms); the one-line
    formatter replaces ``rich_utils.rich_format_error`` only once such an error is raised, so a
    command that parses cleanly never imports rich."""

    def make_context(self, *args, **kwargs):
        try:
            return super().make_context(*args, **kwargs)
        except typer.TyperException:                 # the group's own usage errors (also: no arguments)
            _install_one_line_usage_errors()
            raise

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except typer.TyperException:                 # an unknown command, a command's usage errors
            _install_one_line_usage_errors()
            raise


class _Graspkit(typer.Typer):
    """The ``graspkit`` app. Called as a program (the console script, ``python -m graspkit``) with a
    command name first, it builds the click command of that command alone (with the group's
    callback and settings): typer otherwise converts all commands' signatures on every start.
    Anything else (``-h``, ``--version``, an unknown name) and :class:`typer.testing.CliRunner`
    build the whole group."""

    def __call__(self, *args, **kwargs):
        words = kwargs.get("args", args[0] if args else None)
        words = sys.argv[1:] if words is None else list(words)
        program = not args and "args" not in kwargs  # the console script or ``python -m graspkit``
        info = _registered_command(self, words[0]) if words else None
        if program:
            _program_environment()
        try:
            if info is None:
                return super().__call__(*args, **kwargs)
            one = copy.copy(self)                    # same settings and callback; one command
            one.registered_commands = [info]
            return typer.Typer.__call__(one, *args, **kwargs)
        except SystemExit as done:                   # click ends a program with sys.exit(status)
            if program:
                _exit_program(done.code)
            raise


def _program_environment() -> None:
    """Settings of the graspkit program's own process (the console script, ``python -m graspkit``;
    not of ``import graspkit``, nor of :class:`typer.testing.CliRunner`), each only where the caller
    did not set the variable (:meth:`os.environ.setdefault`); processes the program starts
    (``batch --processes``, Dask workers) inherit them. Set before the command imports numpy.

    * ``OPENBLAS_NUM_THREADS=1``: OpenBLAS (numpy's BLAS) otherwise starts a pool of worker threads
      at ``import numpy`` (one per core) whose idle workers spin on the other cores for the whole
      run: on this 2-core machine ``graspkit validate`` took ~50 ms more wall time (median) and
      ~60 ms more CPU. graspkit's matrices (at most a few hundred rows) gain nothing from threaded
      BLAS, and the numbers are the same: the outputs of validate, analyze, modes, taxonomy, forces
      and quality on every shipped config were identical with one and two threads
      (``tests/test_startup.py`` compares analyze and modes on two of them).
      Dask's workers set the same by default. To let OpenBLAS use more threads in the program, set
      ``OPENBLAS_NUM_THREADS`` yourself (e.g. to the number of cores).
    * ``PYDANTIC_DISABLE_PLUGINS=1``: the first pydantic validator of a process (the config schema)
      otherwise looks for pydantic plugins in the metadata of every installed distribution (~5 ms
      here with 172 of them); the program uses none, and typer builds its own adapters with plugins
      disabled likewise. To have pydantic load its plugins in the program, set the variable to an
      empty value (``PYDANTIC_DISABLE_PLUGINS= graspkit ...``)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "1")


def _exit_program(code) -> None:
    """End the program with status ``code`` without the interpreter's module teardown.

    Freeing every module's objects at exit (numpy, Pinocchio's and coal's Boost.Python types,
    pydantic's schemas) costs ~30 ms, more than a small command's work. The exit functions run as
    in a normal exit (:mod:`atexit`: the viewer's ``stop``, logging's flush, ``weakref.finalize``
    clean-ups), the standard streams are flushed, then :func:`os._exit` ends the process. Returns
    (and the caller's normal ``sys.exit`` follows) when another non-daemon thread is running, which
    a normal exit would wait for, or when ``code`` is not an exit status."""
    import atexit
    import threading

    status = 0 if code is None else code
    if not isinstance(status, int) or any(
            t is not threading.main_thread() and not t.daemon and t.is_alive() for t in threading.enumerate()):
        return
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):            # a closed pipe or stream: nothing more can be said
            status = status or 120               # Python's own status for a failed flush at exit
    os._exit(status)


def _registered_command(app: typer.Typer, name: str):
    """The registered command (typer ``CommandInfo``) invoked as ``name``, or None."""
    from typer.main import get_command_name

    for info in app.registered_commands:
        if (info.name or get_command_name(info.callback.__name__)) == name:
            return info
    return None


app = _Graspkit(
    name="graspkit",
    help="Quasi-static grasp analysis for synergistic underactuated hands (Fundamental Grasp Matrix, "
         "GEROME-B, task subspaces).",
    cls=_OneLineErrorsGroup,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _print_version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"graspkit {__version__}")
        raise typer.Exit()


@app.callback()
def _main(version: bool = typer.Option(False, "--version", "-V", callback=_print_version, is_eager=True,
                                       help="Print the graspkit version and exit.")) -> None:
    """Quasi-static grasp analysis for synergistic underactuated hands (Fundamental Grasp Matrix,
    GEROME-B, task subspaces)."""


class Fmt(str, Enum):
    text = "text"
    json = "json"
    markdown = "markdown"


class TextJson(str, Enum):
    text = "text"
    json = "json"


class SymFmt(str, Enum):
    text = "text"
    latex = "latex"
    markdown = "markdown"
    json = "json"


class Model(str, Enum):
    rigid = "rigid"
    elastic = "elastic"
    soft_synergy = "soft_synergy"
    eigengrasp = "eigengrasp"


EXIT_USER_ERROR = 2


def _fail(msg: str) -> None:
    typer.echo(one_line(msg), err=True)     # always one line, no control characters
    raise typer.Exit(EXIT_USER_ERROR)


def _usage_error_one_line(err) -> None:
    """A command-line usage error (unknown option, missing argument, value of the wrong type) as one
    line ``graspkit view: Invalid value for '--port': ... (see graspkit view -h)`` instead of
    typer's box; typer calls it through ``rich_utils.rich_format_error`` (exit status 2 as before)."""
    ctx = getattr(err, "ctx", None)
    where = ctx.command_path if ctx is not None else "graspkit"
    typer.echo(one_line(f"{where}: {err.format_message()}" + (f" (see {where} -h)" if ctx is not None else "")),
               err=True)


def _install_one_line_usage_errors() -> None:
    """Make :func:`_usage_error_one_line` the formatter of typer's usage errors (the one place where
    command-line errors are formatted); called on the error path only (:class:`_OneLineErrorsGroup`)."""
    try:
        from typer import rich_utils
    except ImportError:  # pragma: no cover - typer without rich
        return
    rich_utils.rich_format_error = _usage_error_one_line


def _errors_as_one_line(fn):
    """Turn GraspkitError into one stderr line + exit 2 (file/field named by ConfigError).

    Numerical failures that an extreme input can still cause deep inside numpy/LAPACK (an SVD
    that does not converge, an overflow), a recursion or memory limit, and operating-system errors
    on a file are also one line naming the config, never a traceback."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        config = kwargs.get("config")
        where = f"{config}: " if config is not None else ""
        try:
            return fn(*args, **kwargs)
        except ConfigError as err:
            msg = str(err)
            if err.file is None and config is not None:
                msg = f"{config}: {msg}"
            _fail(msg)
        except GraspkitError as err:
            _fail(f"{where}{err}")
        except FileNotFoundError as err:
            _fail(f"{err.filename or config}: file not found")
        except OSError as err:
            _fail(f"{err.filename or config}: {err.strerror or err}")
        except RecursionError:
            _fail(f"{where}input nested too deeply")
        except MemoryError:
            _fail(f"{where}out of memory (an input is too large; see the limits in docs/config.md)")
        except (ArithmeticError, ValueError) as err:
            import numpy as np

            if isinstance(err, (np.linalg.LinAlgError, ArithmeticError)):
                _fail(f"{where}numerical failure: {type(err).__name__}: {err} (are some values extreme?)")
            _internal(where, err)
        except (typer.Exit, typer.Abort):
            raise
        except Exception as err:  # noqa: BLE001 (the last line of defence: one line, never a traceback)
            _internal(where, err)

    return wrapper


def _internal(where: str, err: Exception) -> None:
    """An error no check anticipated: one line (with ``GRASPKIT_DEBUG=1``: the traceback)."""
    if os.environ.get("GRASPKIT_DEBUG"):
        raise err
    _fail(f"{where}internal error: {type(err).__name__}: {err} (set GRASPKIT_DEBUG=1 for the traceback)")


def _check_out(out: Path, inputs=(), option: str = "--out", what: str = "the input config") -> None:
    """Refuse an output that is one of ``inputs`` (by inode: links too), a folder, a socket, or
    inside a missing folder (:func:`graspkit.io.output.check_output`).

    Commands call it before loading anything, so a bad ``--out`` fails fast; after loading,
    :func:`_write` checks again against every file the run read (URDF, meshes, synergies)."""
    check_output(out, {p: what for p in inputs if p is not None}, option=option)


def _write(text: str, out: Optional[Path] = None, inputs=None, option: str = "--out") -> None:
    """Print ``text`` (ending in one newline, control characters removed) or write it safely to
    ``out`` (:func:`graspkit.io.output.write_text`: ``-`` is stdout, devices are written in place,
    files atomically, never one of ``inputs``)."""
    text = terminal(text)
    if not text.endswith("\n"):
        text += "\n"
    if out is None:
        sys.stdout.write(text)
        return
    kind = write_text(out, text, inputs, option=option)
    if kind not in ("stdout", "device"):
        typer.echo(f"wrote {one_line(out)}", err=True)


def _json(obj) -> str:
    """JSON text of a result dictionary (numpy -> lists, NaN/inf -> null)."""
    from .report.analysis import to_json

    return to_json(obj)


def _split_names(s: Optional[str]) -> Optional[list[str]]:
    if s is None:
        return None
    names = [x.strip() for x in s.split(",") if x.strip()]
    return names or None


# ----------------------------------------------------------------------------------------------
@app.command()
@_errors_as_one_line
def analyze(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML)."),
    format: Fmt = typer.Option(Fmt.text, "--format", "-f", help="Report format."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write the report to FILE (not the config)."),
    model: Optional[Model] = typer.Option(None, "--model", help="Actuation model (default: the config's)."),
    inputs: Optional[str] = typer.Option(None, "--inputs", help="Comma-separated FGM inputs, e.g. u,sigma_r."),
):
    """Analyse a grasp: model summary, ranks, internal forces, compliance/stiffness, subspaces."""
    from .api import load
    from .report.analysis import render

    if out is not None:
        _check_out(out, [config])
    g = load(config)
    res = g.analyze(model=model.value if model else None, inputs=_split_names(inputs))
    _write(render(res.to_dict(), format.value), out, g.input_files())


def _parse_set(items: list[str]) -> dict[str, list[float]]:
    values: dict[str, list[float]] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"expected NAME=V1,V2,..., got {item!r}", field="--set")
        name, _, rhs = item.partition("=")
        name = name.strip()
        if not name:
            raise ConfigError(f"missing variable name in {item!r}", field="--set")
        if name in values:
            raise ConfigError(f"{name} is set twice", field=f"--set {name}")
        try:
            vals = [float(x) for x in rhs.replace(" ", "").strip("[]").split(",") if x != ""]
        except ValueError:
            raise ConfigError(f"values of {name} must be numbers, got {rhs!r}", field=f"--set {name}") from None
        if not vals:
            raise ConfigError(f"no values for {name}", field=f"--set {name}")
        if not all(v == v and abs(v) != float("inf") for v in vals):
            raise ConfigError(f"values of {name} must be finite, got {rhs!r}", field=f"--set {name}")
        values[name] = vals
    return values


@app.command()
@_errors_as_one_line
def respond(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML)."),
    set_: List[str] = typer.Option([], "--set", "-s", help="Input value NAME=V1,V2,... (repeatable; unset inputs are 0)."),
    inputs: Optional[str] = typer.Option(None, "--inputs", help="Comma-separated FGM inputs (default: the config's), "
                                                                "e.g. w,sigma_r or u,sigma_r."),
    model: Optional[Model] = typer.Option(None, "--model", help="Actuation model (default: the config's)."),
    format: Fmt = typer.Option(Fmt.text, "--format", "-f", help="Output format (json: variable -> vector)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write to FILE."),
):
    """Find-X: the response of every FGM variable to the given inputs."""
    from .api import load
    from .report.analysis import response_json, response_markdown, response_text

    values = _parse_set(set_)
    if not values:
        typer.echo("note: no --set given: every input is zero, so is the response", err=True)
    if out is not None:
        _check_out(out, [config])
    g = load(config)
    from .exceptions import ArgumentError

    try:
        r = g.respond(inputs=_split_names(inputs), model=model.value if model else None, **values)
    except ArgumentError as err:                     # a value count or a name of --set
        raise ConfigError(str(err), file=str(config), field="--set") from None
    import numpy as np

    overflow = [k for k, v in r.values.items() if not np.all(np.isfinite(np.asarray(v, dtype=float)))]
    if overflow:
        raise ConfigError(f"the response overflows (not finite in {', '.join(overflow)}): the --set values are "
                          "too large", file=str(config), field="--set")
    text = {"json": response_json, "markdown": response_markdown, "text": response_text}[format.value](r)
    _write(text, out, g.input_files())


@app.command()
@_errors_as_one_line
def realize(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML)."),
    target: List[str] = typer.Option(..., "--target", "-t", help="Desired variation NAME=V1,V2,... (repeatable), "
                                                                 "e.g. u=0.001,0,0 or f=1,0,-1,0."),
    zero: Optional[str] = typer.Option(None, "--zero", help="Variables held at zero (default: w,f for a target on u "
                                                            "— a kinematic grasp displacement, eq. 53; w,u for a "
                                                            "target on f — a pure squeeze, eq. 51)."),
    model: Optional[Model] = typer.Option(None, "--model", help="Actuation model (default: the config's)."),
    format: TextJson = typer.Option(TextJson.text, "--format", "-f", help="Output format."),
):
    """The inputs and the full response that realise a desired δu or δf (§9: eqs. 70-72, 80-82), or why not."""
    from .api import load, with_default_inputs
    from .analysis.subspaces import realize as realize_target
    from .report.modes import realization_text

    values = _parse_set(target)
    if zero is None:
        zero_set = ("w", "u") if "f" in values and "u" not in values else ("w", "f")
    else:
        zero_set = tuple(_split_names(zero) or ())
    g = load(config)
    system = with_default_inputs(g.system(model=model.value if model else None))
    for option, names in (("--target", list(values)), ("--zero", list(zero_set))):
        unknown = [n for n in names if n not in system.names]
        if unknown:
            raise ConfigError(f"{', '.join(unknown)} {'is not a variable' if len(unknown) == 1 else 'are not variables'}"
                              f" of the {system.model} FGM (variables: {', '.join(system.names)})", field=option)
    r = realize_target(system, values, zero_set, g.rtol)
    if format.value == "json":
        _write(_json(r.to_dict()))
        return
    _write(realization_text(r))


@app.command()
@_errors_as_one_line
def validate(config: Path = typer.Argument(..., help="Grasp configuration (YAML).")):
    """Check a configuration without analysing it: schema, hand/links/joints, preload balance."""
    from .api import load

    g = load(config)
    b = g.built
    system = g.system()                   # checks the actuation model and the inputs
    c = sum(ct.size for ct in b.contacts)
    typer.echo(one_line(f"ok: {config}: hand {g.hand.name} ({len(g.hand.joint_names)} joints), {len(b.contacts)} contacts "
               f"(c = {c}), actuation {g.config.actuation}"
               + (f" with {b.S.shape[1]} synerg{'y' if b.S.shape[1] == 1 else 'ies'}" if b.S is not None and g.config.actuation in ("soft_synergy", "eigengrasp") else "")
               + f", FGM {system.shape[0]}x{system.shape[1]} (inputs {', '.join(system.inputs)})"
               + f", preload balance |G f + w| = {b.balance_error:.2g}"))
    for n in b.notes:
        typer.echo(f"  note: {one_line(n)}")


@app.command()
@_errors_as_one_line
def schema(out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write the JSON Schema to FILE.")):
    """Print the JSON Schema of the configuration files (for editor completion)."""
    import json

    from .config.schema import json_schema

    _write(json.dumps(json_schema(), indent=2), out)


@app.command()
@_errors_as_one_line
def symbolic(
    model: Model = typer.Option(Model.soft_synergy, "--model", help="Actuation model."),
    format: SymFmt = typer.Option(SymFmt.text, "--format", "-f", help="Output format."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write to FILE."),
):
    """Symbolic GEROME-B: the canonical form of the FGM of MODEL in block symbols."""
    from .report.symbolic import symbolic_report

    _write(symbolic_report(model.value, format.value), out)


@app.command()
@_errors_as_one_line
def modes(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML)."),
    subspace: Optional[str] = typer.Option(None, "--subspace", help="Only this subspace (e.g. pure_squeeze)."),
    format: TextJson = typer.Option(TextJson.text, "--format", "-f", help="Output format."),
    method: str = typer.Option("svd", "--method", help="svd or rref."),
):
    """The task-subspace modes: the named basis of each subspace (rows f, u, q and input components,
    columns modes), the one the viewer and the figures show."""
    from .api import load, with_default_inputs
    from .analysis.subspaces import SUBSPACE_NAMES
    from .report.modes import modes_dict, modes_text

    if subspace is not None and subspace not in SUBSPACE_NAMES:
        raise ConfigError(UnknownName("subspace", subspace, SUBSPACE_NAMES, n=1).message, field="--subspace")
    if method not in ("svd", "rref"):
        raise ConfigError(f"method must be svd or rref, got {method!r}", field="--method")
    g = load(config)
    system = with_default_inputs(g.system())
    if format.value == "json":
        _write(_json(modes_dict(system, subspace, g.rtol, method, g.built.synergy_names)))
    else:
        _write(modes_text(system, subspace, g.rtol, method, g.built.synergy_names))


@app.command()
@_errors_as_one_line
def taxonomy(
    config: Optional[Path] = typer.Argument(None, help="Grasp configuration (YAML); adds the census of that grasp."),
    format: TextJson = typer.Option(TextJson.text, "--format", "-f", help="Output format."),
    model: Model = typer.Option(Model.soft_synergy, "--model", help="Model of the generic sieve (without CONFIG)."),
):
    """Section 7: the generic sieve of nullity patterns, and the census of one grasp (with CONFIG)."""
    from .report.taxonomy import taxonomy_report, taxonomy_text

    system, rtol = None, None
    if config is not None:
        from .api import load

        g = load(config)
        system, rtol = g.system(), g.rtol
    kw = {} if rtol is None else {"rtol": rtol}
    if format.value == "json":
        _write(_json(taxonomy_report(system, model=model.value, **kw)))
    else:
        _write(taxonomy_text(system, model=model.value, **kw))


# command bodies too long for the typer functions (tests call them directly) -----------------------
def _load(config):
    from .api import load

    return load(config)


def _exit(rc) -> None:
    """Command helpers may return an exit status (int); anything else means success."""
    if isinstance(rc, int) and not isinstance(rc, bool) and rc != 0:
        raise typer.Exit(rc)


#: actuation models whose modes ``--mode <model>:<mode>`` adds to the scene (next to the config's own)
EXTRA_MODELS = ("elastic", "rigid")


def cli_view(config, mode: str | None = None, scale: float = 1.0, port: int | None = None, html=None,
             *, wait: bool = True, mu: float | None = None):
    """``graspkit view``: serve the scene on 127.0.0.1 and print its URL (blocks until Ctrl-C when
    ``wait``), or with ``html`` write a static page that renders offline and return.

    ``mode``: a mode name, kind or ``kind:k`` of the config's actuation model (default: the first
    mode); ``none``: the scene alone; ``all``: every mode in sequence. ``elastic:<mode>`` (or
    ``rigid:<mode>``, or just ``elastic``) adds that model's modes to the scene (named
    ``elastic_<mode>``) and shows the one asked for, e.g. the fully actuated kinematic
    displacements next to a synergy model's. The page's selector shows any other mode. ``mu``: also
    the friction cones coloured by margin and the optimal forces of ``graspkit forces``
    (graspkit.viz.friction)."""
    from .viz import GraspScene
    from .viz.animate import resolve_mode

    problem = _load(config)
    extra = ()
    head = (mode or "").replace("-", "_").split(":")[0].split("_")[0]
    if head in EXTRA_MODELS and head != problem.config.actuation:
        extra = (head,)          # e.g. --mode elastic:kinematic: the fully actuated modes as well
    from .exceptions import ViewerError

    try:      # --html: an offline scene (no server process, no port)
        scene = GraspScene(problem, port=port, scale=scale, extra_models=extra, offline=html is not None)
    except ViewerError as err:
        raise ConfigError(str(err), field="--port") from None
    try:
        name = resolve_mode(scene.modes, mode) if mode is not None else next(iter(scene.modes), "none")
    except UnknownName as err:
        scene.close()
        raise ConfigError(err.message, field="--mode") from None
    if html is not None and name is None and scene.modes:
        scene.show_mode(next(iter(scene.modes)), animate=False)   # the page plays the modes in turn itself
        scene.current_mode = None
    else:
        scene.show_mode(name)
    friction_line = None
    if mu is not None:
        from .grasp_forces import grasp_forces
        from .viz.friction import draw_friction, friction_legend

        try:
            rep = grasp_forces(problem, mu).to_dict()
        except GraspkitError:
            scene.close()
            raise
        draw_friction(scene, rep)
        friction_line = friction_legend(rep, scene)
    for w in scene.warnings:
        print(f"warning: {one_line(w)}")
    shown = {None: "all, in sequence", "none": "none (the scene alone)"}.get(name, name)
    if html is not None:
        try:
            out = scene.save_html(html, problem.input_files())
        finally:
            scene.close()
        print(f"wrote {one_line(out)} (mode: {shown}; {len(scene.modes)} modes in its selector)")
        _print_legend(scene, name, friction_line)
        return scene
    import signal

    def stop(signum, frame):                     # SIGTERM / SIGHUP: stop the server like Ctrl-C
        raise KeyboardInterrupt

    old = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGHUP)} if wait else {}
    try:                                # serving: Ctrl-C at any moment stops the server and exits 0
        print(f"graspkit viewer: {scene.url}  (Ctrl-C stops it)")
        print(f"mode: {shown}; {len(scene.modes)} modes in the page's selector")
        _print_legend(scene, name, friction_line)
        if wait:
            import time

            while scene.server.running:
                time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        if wait:
            scene.close()
            for sig, h in old.items():
                signal.signal(sig, h)
    return scene


def _print_legend(scene, name, friction_line: str | None = None) -> None:
    print(terminal(scene.legend))
    if name != "none":
        print(terminal(scene.modes_legend(name)))
    if friction_line:
        print(terminal(friction_line))


def cli_plot(config, out, model: str | None = None) -> "object":
    """``graspkit plot``: Figure 4 / 6 style panels of a planar grasp to ``out`` (PNG), one per mode
    of the config's actuation model (or ``model``)."""
    from .viz import plot_grasp

    problem = _load(config)
    if not problem.linearization.planar:
        raise ConfigError("graspkit plot draws planar grasps (plane: xy); use graspkit view for this grasp",
                          file=str(config))
    import io

    fig = plot_grasp(problem, model=model)
    buf = io.BytesIO()
    fmt = Path(str(out)).suffix.lstrip(".").lower()
    fig.savefig(buf, format=fmt if fmt in fig.canvas.get_supported_filetypes() else "png")
    # then the safe write: never over an input, atomic, devices in place
    write_bytes(out, buf.getvalue(), problem.input_files())
    print(f"wrote {one_line(out)} ({fig.graspkit_model} model, {len(fig.graspkit_modes)} panels: "
          f"{', '.join(fig.graspkit_modes)})")
    return fig


def _batch_entry(g, path, mu: float | None = None) -> tuple:
    """``(name, linearization, rtol[, force model])`` of a loaded grasp for the batch engine."""
    name = getattr(g.config, "name", None) or Path(path).stem
    if mu is None:
        return name, g.linearization, getattr(g.config, "rtol", None)
    from .grasp_forces import problem_force_model

    return name, g.linearization, getattr(g.config, "rtol", None), problem_force_model(g, mu)


def cli_batch(configs: Sequence[str], synergies: str, out: str | None = None, require: str | None = None,
              workers: int | None = None, scheduler: str | None = None, *, chunk: int | None = None,
              console=None, progress: bool | None = None, mu: float | None = None,
              processes: int | None = None) -> int:
    """``graspkit batch CONFIG [CONFIG ...] --synergies FILE [--out F] [--require EXPR] [--workers N]
    [--scheduler ADDRESS] [--processes N]``: evaluate all candidates on all grasps, write the table,
    print a summary.

    Uses the Dask engine when ``workers`` or ``scheduler`` is given; ``processes`` runs the local
    engine's chunks on that many worker processes. ``mu`` adds the columns
    ``mu_star`` and ``friction_margin`` (cone programs per candidate: much slower than the rest). Returns the exit status (0);
    user errors raise :class:`~graspkit.exceptions.GraspkitError` (the CLI prints them, status 2).
    """
    from rich.console import Console

    from .batch.candidates import load_candidates
    from .batch.engine import TableWriter, run_batch, run_batch_dask
    from .batch.require import parse_require
    from .report.batch import rows_table, summary_table

    from .io.output import LockedOutput

    console = console or Console(stderr=is_stdout(out))      # --out -: the table on stdout, the rest on stderr
    opts = {"progress": progress} | ({} if chunk is None else {"chunk": chunk})   # default: DEFAULT_CHUNK
    if not configs:
        raise ConfigError("give at least one grasp configuration")
    req = parse_require(require)                     # fail fast on a bad expression
    inputs = {str(p): "an input config" for p in configs} | {str(synergies): "the candidates file"}
    if out is not None:
        kind = check_output(out, inputs)             # cheap checks first; nothing is opened yet
        suf = Path(out).suffix.lower()
        if kind in ("stdout", "device"):
            pass                                     # CSV, written in place
        elif suf == ".parquet":
            try:
                import pyarrow  # noqa: F401
            except ImportError:
                raise ConfigError("parquet output needs pyarrow (pip install pyarrow), or write .csv", file=str(out),
                                  field="--out") from None
        elif suf not in (".csv", ".txt"):
            raise ConfigError(f"unknown output type {suf!r}; use .csv or .parquet", file=str(out), field="--out")
    cands = load_candidates(synergies)
    grasps, names = [], set()
    for p in configs:
        g = _load(p)
        inputs |= {k: v for k, v in g.input_files().items() if k not in inputs}
        name, lin, rtol, *friction = _batch_entry(g, p, mu)
        base, k = name, 2
        while name in names:
            name, k = f"{base}#{k}", k + 1
        names.add(name)
        grasps.append((name, lin, rtol, *friction))
    # every input is read: lock the output (a second run on it is refused); the engine truncates it
    # once the candidates are checked against every grasp
    locked = None if out is None else LockedOutput(out, inputs)
    try:
        if workers is not None or scheduler is not None:
            res = run_batch_dask(grasps, cands, workers=workers, scheduler=scheduler, out=locked, require=req, **opts)
        else:
            res = run_batch(grasps, cands, out=locked, require=req, processes=processes, **opts)
    finally:
        if locked is not None:
            locked.close(discard=True)
    console.print("grasps: " + "; ".join(f"g{i + 1} = {terminal(g)}" for i, g in enumerate(res.grasps)), markup=False)
    if res.n_rows <= 40:
        console.print(rows_table(res))
    console.print(summary_table(res))
    rate = res.n_rows / res.elapsed if res.elapsed > 0 else float("inf")
    console.print(f"{res.n_rows} rows in {res.elapsed:.2f} s ({rate:,.0f} rows/s, engine {res.engine})"
                  + (f"; written to {one_line(res.out)}" if res.out else ""), markup=False)
    return 0


@app.command()
@_errors_as_one_line
def view(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML)."),
    mode: Optional[str] = typer.Option(None, "--mode", help="Mode shown first (e.g. pure_squeeze, kinematic:1; "
                                                            "default: the first; none: the scene alone; all: "
                                                            "every mode in sequence). The page selects any other."),
    scale: float = typer.Option(1.0, "--scale", help="Scale of the animated displacement."),
    port: Optional[int] = typer.Option(None, "--port", help="MeshCat web server port (bound to 127.0.0.1)."),
    html: Optional[Path] = typer.Option(None, "--html", help="Write a static HTML scene to FILE instead of serving."),
    mu: Optional[float] = typer.Option(None, "--mu", help="Also draw the friction cones (coloured by margin) and the "
                                                          "optimal forces for this friction coefficient."),
):
    """Show the grasp in the browser (MeshCat): hand, contacts, forces, modes."""
    _positive_option(mu, "--mu")
    import math

    if not math.isfinite(scale):
        raise ConfigError(f"must be a finite number, got {scale}", field="--scale")
    if port is not None and not 1 <= port <= 65535:
        raise ConfigError(f"must be a port number 1..65535, got {port}", field="--port")
    if html is not None:
        _check_out(html, [config], "--html")
    _exit(cli_view(config=config, mode=mode, scale=scale, port=port, html=html, mu=mu))


@app.command()
@_errors_as_one_line
def plot(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML)."),
    out: Path = typer.Option(..., "--out", "-o", help="Figure file (PNG)."),
    model: Optional[Model] = typer.Option(None, "--model", help="Actuation model (default: the config's)."),
):
    """Draw a planar grasp (matplotlib) to FILE.png: one panel per mode of its actuation model."""
    _check_out(out, [config])
    _exit(cli_plot(config=config, out=out, model=model.value if model else None))


@app.command()
@_errors_as_one_line
def batch(
    configs: List[Path] = typer.Argument(..., help="One or more grasp configurations (YAML)."),
    synergies: Path = typer.Option(..., "--synergies", help="Candidate synergy matrices: .npy stack (N x nq x ns), .npz (S, or s1, s2, ... of mixed widths), "
                                   ".csv (one matrix, joint names in the first column) or .yaml (candidates: list)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="results.csv or results.parquet."),
    require: Optional[str] = typer.Option(None, "--require", help="Keep candidates satisfying EXPR "
                                                                  "(e.g. 'pure_squeeze >= 1 and spurious_squeeze == 0')."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Number of local workers."),
    processes: Optional[int] = typer.Option(None, "--processes", help="Local engine: evaluate the chunks on N worker "
                                                                      "processes (default: threads; processes use every core)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler ADDRESS."),
    mu: Optional[float] = typer.Option(None, "--mu", help="Friction coefficient: adds the columns mu_star and "
                                                          "friction_margin (one cone program per candidate)."),
):
    """Evaluate many candidate synergy matrices on one or more grasps (vectorised; Dask)."""
    if workers is not None and workers < 1:
        raise ConfigError(f"must be at least 1, got {workers}", field="--workers")
    if processes is not None and processes < 1:
        raise ConfigError(f"must be at least 1, got {processes}", field="--processes")
    if processes is not None and (workers is not None or scheduler is not None):
        raise ConfigError("is for the local engine; --workers and --scheduler choose the Dask engine",
                          field="--processes")
    _positive_option(mu, "--mu")
    if out is not None:
        _check_out(out, configs)
        _check_out(out, [synergies], what="the candidates file")
    _exit(cli_batch(configs=configs, synergies=synergies, out=out, require=require,
                                               workers=workers, scheduler=scheduler, mu=mu, processes=processes))


def _floats(text: Optional[str], option: str) -> Optional[list[float]]:
    if text is None:
        return None
    try:
        vals = [float(x) for x in text.strip("[]").split(",") if x.strip()]
    except ValueError:
        raise ConfigError(f"expected numbers V1,V2,..., got {text!r}", field=option) from None
    if not vals or not all(v == v and abs(v) != float("inf") for v in vals):
        raise ConfigError(f"expected finite numbers V1,V2,..., got {text!r}", field=option)
    return vals


def _positive_option(x: Optional[float], option: str) -> None:
    if x is not None and not (0 < x < float("inf")):
        raise ConfigError(f"must be positive and finite, got {x:g}", field=option)


@app.command()
@_errors_as_one_line
def forces(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML)."),
    mu: Optional[float] = typer.Option(None, "--mu", help="Friction coefficient of every contact (default: the config's)."),
    fmin: Optional[float] = typer.Option(None, "--fmin", help="Smallest normal force [N] (default: the config's)."),
    fmax: Optional[float] = typer.Option(None, "--fmax", help="Largest contact force magnitude [N] (default: the config's)."),
    sigma_r: Optional[str] = typer.Option(None, "--sigma-r", help="Command change V1,V2,... for at_command (default 0: the preload)."),
    direction: List[str] = typer.Option([], "--direction", help="Disturbance direction w1,...,wk or an axis (+fz, -mx) (repeatable; "
                                                               "default: ± each axis of w)."),
    format: TextJson = typer.Option(TextJson.text, "--format", "-f", help="Output format."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write to FILE."),
):
    """Forces under friction: margins at a command, the optimal command, mu*, the largest disturbances."""
    from .api import load
    from .grasp_forces import grasp_forces
    from .report.forces import forces_text

    _positive_option(mu, "--mu")                       # limits are checked with the config's (grasp_forces)
    cmd = _floats(sigma_r, "--sigma-r")
    if out is not None:
        _check_out(out, [config])
    g = load(config)
    d = grasp_forces(g, mu, fmin=fmin, fmax=fmax, sigma_r=cmd, directions=direction or None).to_dict()
    _write(_json(d) if format.value == "json" else forces_text(d), out, g.input_files())


@app.command()
@_errors_as_one_line
def quality(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML)."),
    mu: Optional[float] = typer.Option(None, "--mu", help="Friction coefficient of every contact (default: the config's)."),
    format: TextJson = typer.Option(TextJson.text, "--format", "-f", help="Output format."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write to FILE."),
):
    """Grasp quality: SynGrasp's indices, synergy-aware indices, Ferrari-Canny epsilon, stiffness."""
    from .api import load
    from .grasp_forces import grasp_quality
    from .report.forces import quality_text

    _positive_option(mu, "--mu")
    if out is not None:
        _check_out(out, [config])
    g = load(config)
    d = grasp_quality(g, mu).to_dict()
    _write(_json(d) if format.value == "json" else quality_text(d), out, g.input_files())


class CloseMode(str, Enum):
    freeze = "freeze"
    rigid = "rigid"
    compliant = "compliant"


@app.command()
@_errors_as_one_line
def close(
    config: Path = typer.Argument(..., help="Grasp configuration (YAML); its joints are the open posture."),
    synergy: Optional[int] = typer.Option(None, "--synergy", metavar="K", help="Close along synergy column K (1-based); default: "
                                                                  "all columns at equal rates."),
    mode: Optional[CloseMode] = typer.Option(None, "--mode", help="freeze (default: stop the joints from a touching "
                                                                  "link back to the base), rigid (stop all at the "
                                                                  "first touch) or compliant (keep driving the "
                                                                  "synergy reference; preload from the springs)."),
    squeeze: Optional[float] = typer.Option(None, "--squeeze", metavar="DSIGMA", help="Drive the synergy reference DSIGMA further "
                                                                    "after the last touch (preload)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="CLOSED.yaml", help="Write the closed config "
                                                                                     "(analyze accepts it) to CLOSED.yaml."),
    format: TextJson = typer.Option(TextJson.text, "--format", "-f", help="Output format."),
):
    """Close the hand onto the object along its synergies; contacts found on the collision surfaces."""
    from .config.close import close_config, close_json, closed_yaml

    if out is not None:
        _check_out(out, [config])
    cc = close_config(config, synergy=synergy, mode=mode.value if mode else None, squeeze=squeeze)
    if out is not None:
        read = {str(config): "the input config"}
        if getattr(cc.hand, "urdf_path", None) is not None:
            read[str(cc.hand.urdf_path)] = "the hand's URDF"
            read.update({str(m): "a mesh of the hand" for m in getattr(cc.hand, "mesh_files", ())})
        _write(closed_yaml(cc, out), out, read)
    if format.value == "json":
        _write(_json(close_json(cc)))
        return
    r = cc.result
    lines = [f"closed {config} ({cc.mode}{'' if cc.synergy is None else f', synergy {cc.synergy}'}): t = {r.t:.6g}, "
             f"sigma = [{', '.join(f'{x:.6g}' for x in cc.sigma)}], {r.evaluations} gap evaluations"]
    lines += [f"  contact {n:10s} {p.link:28s} gap {p.gap * 1e3:9.4g} mm at [{', '.join(f'{x:.6f}' for x in p.point)}]"
              f" normal [{', '.join(f'{x:.4f}' for x in p.normal)}]" for n, p in r.contacts.items()]
    lines += [f"  stopped {j}: {why}" for j, why in r.stopped.items()]
    if cc.preload is not None:
        lines.append(f"  preload from the joint springs: |J^T f - tau| = {cc.preload_residual:.3g}")
    lines += [f"  note: {n}" for n in cc.notes]
    if out is None:
        lines.append("  (give --out CLOSED.yaml to write the closed config)")
    _write("\n".join(lines))


@app.command()
@_errors_as_one_line
def models(format: TextJson = typer.Option(TextJson.text, "--format", "-f", help="Output format.")):
    """List the loadable hand and robot models (example-robot-data names, bundled models) and their hands."""
    from .kinematics.robot import models_table

    rows = models_table()
    if format.value == "json":
        _write(_json(rows))
        return
    w = max(len(r["name"]) for r in rows)
    lines = [f"{'name':{w}s}  hands (root links, for hand: {{model: NAME, root_link: LINK}})"]
    lines += [f"{r['name']:{w}s}  {', '.join(r['hands']) if r['hands'] else '-'}" for r in rows]
    _write("\n".join(lines))


@app.command()
def version():
    """Print the graspkit version."""
    from ._version import __version__

    typer.echo(__version__)


def main() -> None:  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
