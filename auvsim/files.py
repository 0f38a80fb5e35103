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
import json
import os
import shutil
import tempfile
import uuid
from pathlib import Path

from .exceptions import AuvsimError

#: The file that lists what the last run wrote into a folder.
INDEX_NAME = ".auvsim-outputs.json"


class OutputError(AuvsimError):
    """The output location cannot be used; the message says why."""


def check_folder(path, what="--out"):
    """Create ``path`` if needed and make sure a file can be written there; return it as a Path."""
    path = Path(path)
    if path.exists() and not path.is_dir():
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
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{what} {path}: is a folder, not a file")
    check_folder(path.parent if str(path.parent) else Path("."), what=f"{what} {path}: folder")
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
        self._stage = Path(tempfile.mkdtemp(dir=self.folder, prefix=".auvsim-staging-"))
        self._done = False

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

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if not self._done:
            self.discard()
        return False
