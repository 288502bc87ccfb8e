"""Atomic file and folder writes: a reader never sees a half-written output."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import shutil
import socket
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from .errors import AsmplanError, InputError, WriteError

NO_SPACE = {errno.ENOSPC, errno.EDQUOT}
FULL_BELOW = 64 * 1024  # bytes free under which a failed write is taken for a full disk


def disk_full(path: str | Path) -> bool:
    """True when the file system holding ``path`` (or its nearest existing parent) is
    (almost) full: how a write that failed inside a library that does not raise
    ``OSError(ENOSPC)`` (USD, rerun) is told apart from other failures."""
    p = Path(path)
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        st = os.statvfs(p)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < FULL_BELOW


_NO_SPACE_TEXT = tuple(os.strerror(e) for e in sorted(NO_SPACE))  # "No space left on device", ...


def _no_space(err: BaseException, where: Path) -> bool:
    """Did ``err`` (raised while writing at ``where``) come from a full disk? An OSError says so
    by its errno; a library's own exception (USD's ``Tf.ErrorException``) by the C library's
    text in its message, or by a disk that is full now."""
    if isinstance(err, WriteError):
        return True
    if isinstance(err, OSError) and err.errno in NO_SPACE:
        return True
    if not isinstance(err, Exception) or isinstance(err, AsmplanError):
        return False
    return any(t in str(err) for t in _NO_SPACE_TEXT) or disk_full(where)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(target: str | Path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it onto ``target`` on success.

    On any exception the temporary file is removed and ``target`` is untouched; a write that
    fails for want of space (``ENOSPC``/``EDQUOT``, or any error while the disk is full) is
    :class:`WriteError` naming ``target``: ``<target>: no space left on device``.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=suffix or target.suffix or ".tmp", dir=target.parent
    )
    os.close(fd)
    tmp_path = Path(tmp)
    # mkstemp makes the file private (0600); the result should get the usual permissions
    os.chmod(tmp_path, 0o666 & ~_umask())
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    except BaseException as err:
        full = _no_space(err, tmp_path)
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        if isinstance(err, WriteError) and err.path != tmp_path:
            raise  # another file's: it names that file already
        if full:  # also a nested write into tmp_path: the user knows ``target``, not our temp name
            raise WriteError(target, getattr(err, "problem", "no space left on device")) from None
        raise


def write_bytes(target: str | Path, chunks: Iterator[bytes] | bytes) -> None:
    """Write ``chunks`` (bytes, or an iterator of bytes) to ``target`` atomically."""
    with atomic_path(target) as tmp, open(tmp, "wb") as f:
        for chunk in [chunks] if isinstance(chunks, bytes) else chunks:
            f.write(chunk)


SCHEMA_STAGING = "asmplan.staging/1"
STAGING_MARKER = ".asmplan-staging"  # in every hidden folder a write makes: who made it, for what
_STEM_MAX = 80  # hidden names beside the target stay well under NAME_MAX (255) for any target name


def _stem(target: Path) -> str:
    """``target.name``, shortened (with a hash of the whole name) when long."""
    name = target.name
    if len(name) <= _STEM_MAX:
        return name
    return f"{name[:64]}~{hashlib.sha1(name.encode('utf-8', 'surrogateescape')).hexdigest()[:10]}"


def _hidden_prefix(target: Path) -> str:
    return f".{_stem(target)}.asmplan-"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _make_hidden(target: Path, kind: str) -> Path:
    """A hidden folder beside ``target`` holding a marker that proves it is this tool's."""
    box = Path(tempfile.mkdtemp(prefix=f"{_hidden_prefix(target)}{kind}.{os.getpid()}.", dir=target.parent))
    marker = {"schema": SCHEMA_STAGING, "kind": kind, "target": str(target), "pid": os.getpid(),
              "host": socket.gethostname()}
    (box / STAGING_MARKER).write_text(json.dumps(marker) + "\n", encoding="utf-8")
    return box


def _ours(box: Path, target: Path | None = None) -> bool:
    """True when ``box`` is a hidden folder of a dead write of this tool (for ``target``)."""
    try:
        marker = json.loads((box / STAGING_MARKER).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return False
    if not isinstance(marker, dict) or marker.get("schema") != SCHEMA_STAGING:
        return False
    if target is not None and marker.get("target") != str(target):
        return False
    pid = marker.get("pid")
    if marker.get("host") == socket.gethostname() and isinstance(pid, int) and pid != os.getpid() and _pid_alive(pid):
        return False  # its writer still runs (the lock says it cannot, but be sure)
    return True


def clean_stale(target: str | Path) -> list[Path]:
    """Remove the hidden staging folders that dead writes of ``target`` left beside it.

    Only folders this module made (named after ``target`` and holding a marker naming
    ``target``, whose process is gone) are removed; call it holding :func:`output_lock`.
    """
    target = Path(target)
    removed = []
    if not target.parent.is_dir():
        return removed
    prefix = _hidden_prefix(target)
    for p in target.parent.iterdir():
        if p.name.startswith(prefix) and not p.is_symlink() and p.is_dir() and _ours(p, target):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


@contextlib.contextmanager
def output_lock(target: str | Path, what: str = "asmplan run") -> Iterator[None]:
    """Exclusive use of the output path ``target`` (flock on a hidden file beside it, released
    by the OS if this process dies; the file is removed when the lock is let go). A second
    writer fails at once with :class:`InputError`."""
    target = Path(target)
    path = target.parent / f"{_hidden_prefix(target)}lock"
    while True:
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(target, f"another {what} is writing this folder now") from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder removed the file between our open and flock: take the new one
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)


Replaceable = Callable[[Path], "str | None"]


def only_empty(folder: Path) -> str | None:
    """The default rule for replacing an existing folder: only an empty one."""
    names = sorted(p.name for p in folder.iterdir())
    return None if not names else f"holds {_listing(names)}"


def _listing(names: list[str], most: int = 3) -> str:
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def resolve_output(target: str | Path, *, force: bool = False) -> Path:
    """The real folder an output path ``target`` names, or :class:`InputError` for a dangerous one.

    A symlink is followed (the link is kept; its target folder is written). The root,
    the home folder, the current folder and its parents are refused unless ``force``:
    a run replaces its whole output folder.
    """
    given = Path(target)
    try:
        real = Path(os.path.realpath(given.expanduser()))
        if any(len(part.encode("utf-8", "surrogateescape")) > 255 for part in real.parts):
            raise InputError(given, "a folder name is longer than 255 bytes")
        if real.exists() and not real.is_dir():
            raise InputError(given, "exists and is not a folder")
        for parent in real.parents:
            if parent.exists():
                if not parent.is_dir():
                    raise InputError(given, f"{parent} is a file, not a folder")
                break
    except OSError as err:
        raise InputError(given, f"cannot use as output folder: {err.strerror or err}") from None
    if not force:
        cwd = Path(os.path.realpath(os.getcwd()))
        home = Path(os.path.realpath(Path.home()))
        why = None
        if real == Path(real.anchor):
            why = "is the root folder"
        elif real == home:
            why = "is your home folder"
        elif real == cwd:
            why = "is the current folder"
        elif real in cwd.parents:
            why = "is a parent of the current folder"
        if why:
            raise InputError(given, f"{why}; asmplan replaces its whole output folder: "
                                    "choose a new folder (or give --force)")
    return real


def replace_dir(new: Path, target: Path, replaceable: Replaceable = only_empty, holder: Path | None = None) -> None:
    """Move the folder ``new`` onto ``target``; an existing ``target`` only when ``replaceable``
    says so, checked again after it is moved aside (so a file added at the last moment is
    never deleted: the folder is put back and :class:`InputError` raised)."""
    if not os.path.lexists(target):
        try:
            os.rename(new, target)  # fails (ENOTEMPTY) if a non-empty folder appeared meanwhile
            return
        except OSError:
            if not os.path.lexists(target):
                raise
    if target.is_symlink() or not target.is_dir():
        raise InputError(target, "appeared during the run and is not a folder; nothing replaced")
    why = replaceable(target)
    if why is not None:
        raise InputError(target, f"{why}; not replaced (move those away, or choose a new folder)")
    old_box = _make_hidden(target, "old")
    try:
        os.rename(target, old_box / "x")
        why = replaceable(old_box / "x")  # nobody can add to it now: it is in our hidden folder
        if why is not None:
            os.rename(old_box / "x", target)
            raise InputError(target, f"{why}; not replaced (move those away, or choose a new folder)")
        try:
            os.rename(new, target)
        except OSError:
            if not target.exists():
                os.rename(old_box / "x", target)
                raise
            raise InputError(target, "was created again during the run; not replaced "
                                     f"(the previous output is in {old_box / 'x'})") from None
    except BaseException:
        if (old_box / "x").exists():
            if os.path.lexists(target):
                raise  # someone else's folder is there now: the old output stays in old_box
            os.rename(old_box / "x", target)  # interrupted between the two renames: put it back
        shutil.rmtree(old_box, ignore_errors=True)
        raise
    shutil.rmtree(old_box, ignore_errors=True)


@contextlib.contextmanager
def atomic_dir(target: str | Path, replaceable: Replaceable = only_empty, *, force: bool = False,
               what: str = "asmplan run") -> Iterator[Path]:
    """Yield a temporary folder beside ``target``; move it onto ``target`` on success.

    The output path is locked for the whole write (a second writer fails at once), the
    hidden folders of dead earlier writes are cleaned, and an existing ``target`` is
    replaced only once the new folder is complete and only when ``replaceable(target)``
    returns None (checked when the write begins and again at the swap). A symlinked
    ``target`` is followed: its target folder is written, the link kept.
    """
    given = Path(target)
    real = resolve_output(given, force=force)
    try:
        real.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(given, f"cannot create its parent folder: {err.strerror or err}") from None
    with output_lock(real, what):
        clean_stale(real)
        if real.exists():
            why = replaceable(real)
            if why is not None:
                raise InputError(given, f"{why}; asmplan replaces its whole output folder: "
                                        "move those away, or choose a new folder")
        box = _make_hidden(real, "staging")
        tmp = box / "out"
        tmp.mkdir()
        os.chmod(tmp, 0o777 & ~_umask())
        try:
            try:
                yield tmp
            except WriteError as err:  # name the file the user will look for, not the hidden one
                if err.path is not None and err.path.is_relative_to(tmp):
                    raise WriteError(given / err.path.relative_to(tmp), err.problem) from None
                raise
            except BaseException as err:
                if _no_space(err, tmp):
                    raise WriteError(given, "no space left on device") from None
                raise
            replace_dir(tmp, real, replaceable)
        finally:
            shutil.rmtree(box, ignore_errors=True)


# past this many characters JSON is written compact: Python's indenting encoder is pure Python
# (5-10 times slower than the compact C one: 2.9 s for an 8,000-step plan, which is no longer
# read by eye anyway)
INDENT_MAX_CHARS = 1_000_000


def dumps_json(data: Any) -> str:
    """``data`` as JSON text: indented (one space) when small, compact past :data:`INDENT_MAX_CHARS`."""
    text = json.dumps(data, allow_nan=False, separators=(",", ":"))
    if len(text) > INDENT_MAX_CHARS:
        return text
    return json.dumps(data, indent=1, allow_nan=False)


def write_json(target: str | Path, data: Any) -> None:
    """Write ``data`` as JSON (indented unless large: :func:`dumps_json`), atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(dumps_json(data) + "\n", encoding="utf-8")


class _NotJSON(ValueError):
    """Python's JSON reader met NaN, Infinity or -Infinity (which JSON does not have)."""


def _no_constant(name: str) -> Any:
    raise _NotJSON(name)


def read_json(path: str | Path) -> Any:
    """Read JSON, raising :class:`asmplan.errors.ModelError` naming the file on failure.

    NaN and Infinity are refused: they are not JSON (Python's reader takes them, its writer
    here does not), and a value read in must be one the tool can write back out."""
    from .errors import ModelError

    path = Path(path)
    if not path.exists():
        raise ModelError(path, "file not found")
    try:
        return json.loads(path.read_text(encoding="utf-8"), parse_constant=_no_constant)
    except _NotJSON as err:
        raise ModelError(path, f"{err.args[0]} is not a JSON number (JSON has no NaN or infinity)") from None
    except UnicodeDecodeError:
        raise ModelError(path, "not a text (JSON) file") from None
    except json.JSONDecodeError as err:
        raise ModelError(path, f"invalid JSON at line {err.lineno}, column {err.colno}: {err.msg}") from None
    except RecursionError:
        raise ModelError(path, "JSON nested too deeply") from None
    except OSError as err:
        raise ModelError(path, f"cannot read: {err.strerror or err}") from None
