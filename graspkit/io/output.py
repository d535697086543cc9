"""Output files that never destroy anything (``--out``, ``--html``, ``batch --out``).

Rules (each refusal is an :class:`~graspkit.exceptions.OutputError`, one line, exit 2):

* ``-`` or ``/dev/stdout`` writes to standard output.
* A target that is any file the run reads (the config, the URDF, meshes, synergy and candidate
  files; compared by inode, so hard links and symbolic links are caught) is refused.
* A folder, a socket or a block device is refused; so is a target inside a missing folder.
* A character device or FIFO (``/dev/null``, ``/dev/full``, a pipe) is written **in place**: it is
  never replaced by a regular file. A write error (``/dev/full``: no space left) is reported.
* A regular file (or a new one) is written to a temporary file created by :mod:`tempfile` in the
  target's folder (``O_CREAT | O_EXCL | O_NOFOLLOW``, unpredictable name, mode 0600), flushed to
  disk and renamed over the target, so a reader sees the old or the new file, never a part. The
  target's permission bits are kept (a new file gets ``0666 & ~umask``). A symbolic link as target
  is followed: the file it points to is replaced and the link kept.
* :class:`LockedOutput` (``batch --out``): opens the target without truncating it, takes an
  exclusive ``fcntl.flock`` (a second run writing the same file is refused), and truncates only
  when :meth:`LockedOutput.start` is called, after every input has been checked.
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path
from typing import Iterable, Mapping

from ..exceptions import OutputError

__all__ = ["is_stdout", "check_output", "write_text", "write_bytes", "LockedOutput", "STDOUT_NAMES"]

#: Targets meaning "standard output".
STDOUT_NAMES = ("-", "/dev/stdout")


def is_stdout(out) -> bool:
    return out is not None and str(out) in STDOUT_NAMES


def _inputs(inputs) -> list[tuple[str, str]]:
    """``[(path, what)]`` from a mapping path -> what, or an iterable of paths / (path, what)."""
    if inputs is None:
        return []
    if isinstance(inputs, Mapping):
        return [(str(p), str(w)) for p, w in inputs.items() if p is not None]
    out = []
    for item in inputs:
        if item is None:
            continue
        if isinstance(item, tuple):
            if item[0] is not None:
                out.append((str(item[0]), str(item[1])))
        else:
            out.append((str(item), "an input file"))
    return out


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(os.path.expanduser(a)) == os.path.realpath(os.path.expanduser(b))


def check_output(out, inputs: Mapping | Iterable | None = None, *, option: str = "--out") -> str | None:
    """Check ``out`` before any work; returns its kind: ``"stdout"``, ``"device"`` (char device /
    FIFO, written in place), ``"file"`` (an existing regular file) or ``"new"``. Raises
    :class:`OutputError` naming ``out`` and ``option``."""
    if out is None:
        return None
    if is_stdout(out):
        return "stdout"
    name = str(out)
    for path, what in _inputs(inputs):
        if _same_file(name, path):
            raise OutputError(f"refusing to overwrite {what} ({path}); choose another {option}", file=name,
                              field=option)
    target = os.path.realpath(os.path.expanduser(name))
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    except OSError as err:
        raise OutputError(f"cannot use: {err.strerror}", file=name, field=option) from None
    if st is None:
        parent = os.path.dirname(target) or "."
        if not os.path.isdir(parent):
            raise OutputError(f"folder {parent} does not exist", file=name, field=option)
        if not os.access(parent, os.W_OK | os.X_OK):
            raise OutputError(f"folder {parent} is not writable", file=name, field=option)
        return "new"
    mode = st.st_mode
    if stat.S_ISDIR(mode):
        raise OutputError("is a directory", file=name, field=option)
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        if not os.access(target, os.W_OK):
            raise OutputError("device is not writable", file=name, field=option)
        return "device"
    if not stat.S_ISREG(mode):
        raise OutputError("is not a regular file, a character device or a pipe (refused)", file=name, field=option)
    parent = os.path.dirname(target) or "."
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"folder {parent} is not writable (the file is replaced atomically)", file=name,
                          field=option)
    return "file"


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _open_device(target: str, name: str, option: str) -> int:
    """Open a character device or FIFO for writing, in place. A FIFO is opened non-blocking first,
    so a pipe that nobody reads is an error instead of a hang; then writes block as usual."""
    flags = os.O_WRONLY | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0)
    try:
        if stat.S_ISFIFO(os.stat(target).st_mode):
            fd = os.open(target, flags | os.O_NONBLOCK)
            os.set_blocking(fd, True)
            return fd
        return os.open(target, flags)
    except OSError as err:
        import errno

        why = "no process is reading the pipe" if err.errno == errno.ENXIO else err.strerror
        raise OutputError(f"cannot open: {why}", file=name, field=option) from None


def write_bytes(out, data: bytes, inputs=None, *, option: str = "--out") -> str:
    """Write ``data`` to ``out`` by the rules of this module; returns the kind written
    (see :func:`check_output`)."""
    kind = check_output(out, inputs, option=option)
    name = str(out)
    if kind == "stdout":
        stream = getattr(sys.stdout, "buffer", None)
        if stream is None:
            sys.stdout.write(data.decode("utf-8"))
        else:
            sys.stdout.flush()
            stream.write(data)
            stream.flush()
        return kind
    target = os.path.realpath(os.path.expanduser(name))
    if kind == "device":
        fd = _open_device(target, name, option)
        try:
            _write_all(fd, data)
        except OSError as err:
            raise OutputError(f"cannot write: {err.strerror}", file=name, field=option) from None
        finally:
            os.close(fd)
        return kind
    mode = None
    if kind == "file":
        mode = stat.S_IMODE(os.stat(target).st_mode)
    folder, base = os.path.split(target)
    tmp = None
    import tempfile                      # on a file write only (a command that writes nothing skips it)

    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=".tmp", dir=folder or ".")
        try:
            _write_all(fd, data)
            os.fchmod(fd, mode if mode is not None else 0o666 & ~_umask())
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
        tmp = None
    except OSError as err:
        raise OutputError(f"cannot write: {err.strerror or err}", file=name, field=option) from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
    return kind


def write_text(out, text: str, inputs=None, *, option: str = "--out") -> str:
    """:func:`write_bytes` of ``text`` in UTF-8."""
    return write_bytes(out, text.encode("utf-8"), inputs, option=option)


class LockedOutput:
    """An output file held under an exclusive lock for a long run (``graspkit batch --out``).

    ``LockedOutput(out, inputs)`` checks the target (:func:`check_output`), opens it without
    truncating (``O_NOFOLLOW`` on the resolved path) and takes ``flock(LOCK_EX | LOCK_NB)``: a
    second run on the same file gets :class:`OutputError` and leaves the file alone. Call
    :meth:`start` once every input is checked: it truncates the file; then :meth:`write` appends
    (flushed and synced) and :meth:`close` releases the lock. Standard output and devices are
    written in place, without a lock.
    """

    def __init__(self, out, inputs=None, *, option: str = "--out"):
        import fcntl

        self.name = str(out)
        self.option = option
        self.kind = check_output(out, inputs, option=option)
        self.fd: int | None = None
        self.started = False
        if self.kind == "stdout":
            return
        target = os.path.realpath(os.path.expanduser(self.name))
        flags = os.O_WRONLY | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOFOLLOW", 0)
        if self.kind == "new":
            flags |= os.O_CREAT
        created = False
        if self.kind == "device":
            self.fd, self._created, self._target = _open_device(target, self.name, option), False, target
            return
        try:
            try:
                self.fd = os.open(target, flags | (os.O_EXCL if self.kind == "new" else 0), 0o666)
                created = self.kind == "new"
            except FileExistsError:                   # appeared meanwhile: open it as it is
                self.fd = os.open(target, flags & ~os.O_CREAT)
        except OSError as err:
            raise OutputError(f"cannot open: {err.strerror}", file=self.name, field=option) from None
        self._created = created
        self._target = target
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self.fd)
            self.fd = None
            raise OutputError("another graspkit run is writing this file (it is locked); wait for it or choose "
                              f"another {option}", file=self.name, field=option) from None

    def start(self) -> None:
        """Truncate the file (a new run, a new table): call after every input has been checked."""
        if self.fd is not None and self.kind != "device":
            os.ftruncate(self.fd, 0)
        self.started = True

    def write(self, text: str) -> None:
        data = text.encode("utf-8")
        if self.kind == "stdout":
            sys.stdout.write(text)
            sys.stdout.flush()
            return
        try:
            _write_all(self.fd, data)
            if self.kind != "device":
                os.fsync(self.fd)
        except OSError as err:
            raise OutputError(f"cannot write: {err.strerror}", file=self.name, field=self.option) from None

    def fileobj(self):
        """A binary file object on the locked descriptor (for writers such as pyarrow's)."""
        return os.fdopen(os.dup(self.fd), "wb")

    def close(self, *, discard: bool = False) -> None:
        """Release the lock; ``discard`` removes a file this object created and never started."""
        if self.fd is None:
            return
        if discard and self._created and not self.started:
            try:
                os.unlink(self._target)
            except OSError:
                pass
        os.close(self.fd)                 # closing the descriptor releases the flock
        self.fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close(discard=exc[0] is not None)
