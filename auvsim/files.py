"""Output locations: checked before the work, written atomically, no stale files left behind.

Every command that writes results (``run``, ``reproduce``, ``verify``, and
the later ones) checks its output location before it starts the expensive
part, so that a bad ``--out`` costs nothing.  The files of one run are
written into a staging folder inside the output folder and moved into place
at the end (``os.replace`` is atomic on one file system): a run that is
killed while saving leaves the previous result as it was, never a
half-written file.  The files a previous run wrote and this one does not
(figures, CSV) are removed, and the command says which.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import re
import shutil
import tempfile
import time
import uuid
from pathlib import Path

from .exceptions import AuvsimError

#: The file that lists what the last run wrote into a folder.
INDEX_NAME = ".auvsim-outputs.json"
#: Staging folders inside an output folder, and the lock file that says one is in use.
STAGING_PREFIX = ".auvsim-staging-"
LOCK_NAME = ".lock"
#: The names :func:`atomic_path` writes to before the rename.
TEMPORARY = re.compile(r"\..+\.[0-9a-f]{32}\.tmp")


class OutputError(AuvsimError):
    """The output location cannot be used; the message says why."""


#: Bytes that :func:`atomic_path` adds to a file's name while it is written (".", ".", 32 hex digits, ".tmp").
TEMPORARY_EXTRA = 38


def _name_max(folder):
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _stat(path, what):
    """Whether ``path`` exists; a path the system refuses to look up (a name too long) is one line."""
    try:
        path.stat()
    except FileNotFoundError:
        return False
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            raise OutputError(f"{what} {str(path)[:60]}...: {exc.strerror} (at most {_name_max('.')} bytes a name)") \
                from None
        return False
    return True


def check_folder(path, what="--out"):
    """Create ``path`` if needed and make sure a file can be written there; return it as a Path."""
    if not str(path).strip():
        raise OutputError(f"{what}: the path is empty (use . for the working directory)")
    path = Path(path)
    if _stat(path, what) and not path.is_dir():
        raise OutputError(f"{what} {path}: is an existing file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{what} {path}: cannot be created ({exc.strerror or exc})") from None
    try:
        with tempfile.NamedTemporaryFile(dir=path, prefix=".auvsim-probe-"):
            pass
    except OSError as exc:
        raise OutputError(f"{what} {path}: cannot be written ({exc.strerror or exc})") from None
    return path


def check_file(path, what="--out"):
    """Make sure the file ``path`` can be written (its folder created); return it as a Path."""
    if not str(path).strip():
        raise OutputError(f"{what}: the path is empty")
    path = Path(path)
    if _stat(path, what) and path.is_dir():
        raise OutputError(f"{what} {path}: is a folder, not a file")
    check_folder(path.parent if str(path.parent) else Path("."), what=f"{what} {path}: folder")
    longest = _name_max(path.parent) - TEMPORARY_EXTRA
    if len(os.fsencode(path.name)) > longest:
        raise OutputError(f"{what} {path.name[:40]}...: a file name of {len(os.fsencode(path.name))} bytes; at most "
                          f"{longest} here (the file is written under a temporary name {TEMPORARY_EXTRA} bytes longer)")
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f"{what} {path}: exists and cannot be overwritten")
    return path


def free_bytes(path):
    """Free space of the file system holding ``path``."""
    return shutil.disk_usage(path).free


@contextlib.contextmanager
def atomic_path(path):
    """A temporary path beside ``path`` to write to; renamed onto ``path`` if the block succeeds.

    A write that fails or is killed leaves no half-written file at ``path``
    (and the previous file there, if any, intact).
    """
    path = Path(path)
    # A fresh name, not mkstemp: the writer creates the file with the user's umask (mkstemp's is 0600).
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_text_atomic(path, text):
    """Write ``text`` to ``path`` through a temporary file in the same folder, then rename."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def exclusive_lock(path, mode="a"):
    """An open handle of ``path`` holding an exclusive lock (``flock``), released when it is closed or its
    process ends, kill -9 included; :class:`BlockingIOError` when another process holds it."""
    handle = open(path, mode)  # noqa: SIM115  (held: the caller closes it)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BaseException:
        handle.close()
        raise
    return handle


def remove_stale_staging(folder):
    """Remove the staging folders of earlier runs into ``folder`` that no live process holds (a run killed by
    SIGKILL, or by SIGTERM before auvsim handled it, leaves one); return their paths.

    A staging folder in use holds an exclusive lock on its lock file; the lock ends with its process.
    A staging folder without a lock file (its run died before it took the lock) is stale after a minute.
    """
    removed = []
    for stage in sorted(Path(folder).glob(STAGING_PREFIX + "*")):
        if not stage.is_dir() or stage.is_symlink():
            continue
        lock = stage / LOCK_NAME
        try:
            if lock.exists():
                exclusive_lock(lock, "r").close()  # free: nobody holds it
            elif time.time() - stage.stat().st_mtime < 60:
                continue
        except BlockingIOError:
            continue  # a live run's
        except OSError:
            continue
        shutil.rmtree(stage, ignore_errors=True)
        removed.append(stage)
    return removed


class StagedOutputs:
    """The files of one run, written into a staging folder and moved into ``folder`` together.

    Use :meth:`path` to get where a file is to be written, then :meth:`commit`.
    If the work raises (or :meth:`discard` is called), nothing in ``folder``
    changes.

    Examples
    --------
    >>> with StagedOutputs(out) as staged:          # doctest: +SKIP
    ...     results.save(ds, staged.path("result.nc"))
    ...     written, removed = staged.commit()
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self.names = []
        self.stale_removed = remove_stale_staging(self.folder)
        self._stage = Path(tempfile.mkdtemp(dir=self.folder, prefix=STAGING_PREFIX))
        # held until this object is done (or the process dies, kill -9 included): a later run sees the
        # lock free and knows the folder is stale
        self._lock = exclusive_lock(self._stage / LOCK_NAME, "w")
        self._done = False

    def mark(self):
        """A mark of what is staged so far (:meth:`drop_since`)."""
        return len(self.names)

    def drop_since(self, mark):
        """Forget the outputs staged after ``mark`` and delete their files (an output cut short)."""
        for name in self.names[mark:]:
            with contextlib.suppress(FileNotFoundError):
                (self._stage / name).unlink()
        del self.names[mark:]

    def path(self, name):
        """Where to write the output file ``name`` (a plain file name)."""
        if Path(name).name != name or name.startswith("."):
            raise ValueError(f"output names are plain file names, got {name!r}")
        if name not in self.names:
            self.names.append(name)
        return self._stage / name

    def commit(self):
        """Move the staged files into place; remove the previous run's files this run did not write.

        Returns
        -------
        (list of Path, list of Path)
            The files written and the stale files removed.
        """
        previous = self._previous_index()
        written = []
        for name in self.names:
            staged = self._stage / name
            if staged.exists():
                os.replace(staged, self.folder / name)
                written.append(self.folder / name)
        kept = {p.name for p in written}
        removed = []
        for name in previous:
            target = self.folder / name
            if name not in kept and Path(name).name == name and target.is_file():
                target.unlink()
                removed.append(target)
        write_text_atomic(self.folder / INDEX_NAME, json.dumps(sorted(kept), indent=1) + "\n")
        self._cleanup()
        self._done = True
        return written, removed

    def discard(self):
        """Drop the staged files; the folder stays as it was."""
        self._cleanup()
        self._done = True

    def _previous_index(self):
        index = self.folder / INDEX_NAME
        try:
            names = json.loads(index.read_text())
        except (OSError, ValueError):
            return []
        return [n for n in names if isinstance(n, str)]

    def _cleanup(self):
        shutil.rmtree(self._stage, ignore_errors=True)
        self._lock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if not self._done:
            self.discard()
        return False
