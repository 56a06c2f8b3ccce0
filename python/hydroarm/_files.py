"""Writing output files atomically: a run that fails leaves nothing half-written."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import tempfile
import threading
from pathlib import Path

# the signals that stop a command (cli.terminate_as_interrupt turns SIGTERM into Ctrl-C's)
_STOPS = {signal.SIGINT, signal.SIGTERM}


def safe_component(name: str) -> str:
    """``name`` (a model's, from its file) as one safe path component, for default output
    folders such as ``out/<name>``: only ``[A-Za-z0-9._-]`` (any other run of characters
    becomes ``_``), no leading or trailing dots, never empty, so never ``.``, ``..``, an
    absolute path or a path into another folder."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip(".") or "model"


def read_text(path: str | os.PathLike, error: type[Exception], hint: str = "") -> str:
    """A user's text file (a CSV, a spec) as UTF-8, a byte-order mark dropped; a file that
    cannot be read or is not UTF-8 raises ``error`` with one line naming it (``hint`` is
    added to the encoding's message, e.g. how to save the file)."""
    path = Path(path)
    try:
        return path.read_bytes().decode("utf-8-sig")
    except OSError as e:
        raise error(f"{path}: cannot read ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text (byte {e.start}){hint}") from None


def check_destination(path: str | os.PathLike, flag: str = "--out") -> None:
    """Refuse, before anything is computed or written, a destination file that cannot be
    written: a folder, something that is not a regular file, an unwritable file, or a path
    whose nearest existing folder is a file or not writable. Raises ``UsageError`` (one line,
    naming ``flag``)."""
    from hydroarm.cli import UsageError

    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{flag} {path}: is a folder, not a file")
    if path.exists() or path.is_symlink():
        if not path.is_file():
            raise UsageError(f"{flag} {path}: exists and is not a regular file")
        if not os.access(path, os.W_OK):
            raise UsageError(f"{flag} {path}: the file is not writable")
    folder = path.parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise UsageError(f"{flag} {path}: {folder} is a file, not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"{flag} {path}: cannot write in {folder}")


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w", **kwargs):
    """Open a temporary file beside ``path``; rename it onto ``path`` only if the block
    finishes without an exception (the temporary file is removed otherwise)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    # mkstemp makes the file private (0600); give it the permissions a plain open() would
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        with os.fdopen(fd, mode, **kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def _signals_held():
    """SIGINT and SIGTERM held back for the block (the renames that swap a set of files in):
    one that arrives meanwhile is raised again when the block ends, so it stops the command
    after the swap, never halfway through it. (Python runs signal handlers on the main
    thread, and the process's other threads may take the signal, so they are held by
    handlers that note them, not by a thread's signal mask.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    # (a handler installed from C, None here, cannot be put back: that signal is left alone)
    old = {s: signal.signal(s, lambda signum, _frame: pending.append(signum)) for s in _STOPS if signal.getsignal(s) is not None}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        if pending:
            signal.raise_signal(pending[0])


def atomic_write_set(files: dict[Path, str], encoding: str = "utf-8") -> None:
    """Write several text files as one set (a URDF and its hydro sidecar): every file into a
    temporary file beside its destination, each flushed to disk, and only then all renamed
    onto their destinations; a failure or a signal before the renames leaves every
    destination as it was and no temporary file behind, and a signal during them is held
    until they are done."""
    temps: list[tuple[str, Path]] = []
    umask = os.umask(0)
    os.umask(umask)
    try:
        for path, text in files.items():
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            temps.append((tmp, path))
            os.chmod(tmp, 0o666 & ~umask)
            with os.fdopen(fd, "w", encoding=encoding) as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
        with _signals_held():
            for tmp, path in temps:
                os.replace(tmp, path)
    except BaseException:
        for tmp, _ in temps:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        raise


def atomic_savefig(fig, path: str | os.PathLike, **kwargs) -> None:
    """``fig.savefig`` through :func:`atomic_write`; the format follows the suffix."""
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    with atomic_write(path, "wb") as f:
        fig.savefig(f, format=fmt, **kwargs)


@contextlib.contextmanager
def staged_output(folder: str | os.PathLike):
    """A set of output files written as a whole: the block writes them into a staging folder
    beside ``folder`` (yielded); only when it finishes without an exception are they moved into
    ``folder`` (made if missing), each by an atomic rename, so that an error, a crash of the
    computation or Ctrl-C before the end leaves ``folder`` as it was — never the new files of
    one run beside the old of another; a signal during the renames is held until they are done.
    Other files in ``folder`` are left alone. The staging folder is removed in every case."""
    import shutil

    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".staging", dir=folder.parent))
    try:
        yield stage
        folder.mkdir(parents=True, exist_ok=True)
        with _signals_held():
            for p in sorted(stage.iterdir()):
                os.replace(p, folder / p.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
