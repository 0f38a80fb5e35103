"""Ctrl-C and SIGTERM: a request to stop, honoured where stopping loses nothing.

Python turns Ctrl-C into a KeyboardInterrupt at whatever line the main thread
runs, inside a save, a progress bar or a finaliser ("Exception ignored ..."),
and SIGTERM kills the process without cleaning up.  Here both signals become a
*request* (:func:`requested` gives its signal number):

- :func:`handled` installs the handlers for a block (the command line's whole
  command); outside a :func:`deferred` block a signal still raises
  :class:`Interrupted` at once (a KeyboardInterrupt), so that long work without
  safe points (a derivation, an import) stops as before;
- inside :func:`deferred` a signal only sets the request, and the code checks
  it at its safe points: the simulation loop between chunks, the tuning's
  sensitivity loops between chunks, a campaign's coordinating loop every
  0.1 s, a save when it is done.  Repeated signals change nothing;
- the workers of a campaign see the request too: threads share it, a process
  pool's workers read a shared event (:func:`worker_init`), and Dask workers
  are told by token (:func:`stop`, :func:`scope`), a run in progress stopping
  within one chunk.

The exit status of an interrupted command is ``128 + signal number`` (130 for
Ctrl-C, 143 for SIGTERM), after everything finished is saved.
"""

from __future__ import annotations

import contextlib
import contextvars
import signal
import threading

#: The signals that request a stop.
SIGNALS = (signal.SIGINT, signal.SIGTERM)

_event = threading.Event()
_signum = [None]
_depth = [0]  # deferred blocks open in the main thread
_previous = [None]  # the handlers handled() replaced, while it is installed
_shared = [None]  # a process pool worker's shared event (worker_init)
_stopped = set()  # tokens told to stop (stop())
_token = contextvars.ContextVar("auvsim_stop_token", default=None)


class Interrupted(KeyboardInterrupt):
    """A stop was requested by a signal (a KeyboardInterrupt: ``except Exception`` does not catch it)."""

    def __init__(self, signum=signal.SIGINT):
        super().__init__(int(signum))
        self.signum = int(signum)

    @property
    def exit_status(self):
        return exit_status(self.signum)


def exit_status(signum):
    """128 + the signal number: 130 for SIGINT, 143 for SIGTERM."""
    return 128 + int(signum)


def signal_name(signum):
    return "Ctrl-C" if int(signum) == signal.SIGINT else signal.Signals(int(signum)).name


def requested():
    """The signal number of a pending stop request (for this thread's task too), or None."""
    if _event.is_set():
        return _signum[0]
    if _shared[0] is not None and _shared[0].is_set():
        return int(signal.SIGINT)
    token = _token.get()
    if token is not None and token in _stopped:
        return int(signal.SIGINT)
    return None


def request(signum=signal.SIGINT):
    """Request a stop (the first request's signal is kept)."""
    if not _event.is_set():
        _signum[0] = int(signum)
        _event.set()


def check():
    """Raise :class:`Interrupted` if a stop is requested."""
    signum = requested()
    if signum is not None:
        raise Interrupted(signum)


def clear():
    _signum[0] = None
    _event.clear()


def _handler(signum, frame):
    request(signum)
    if _depth[0] == 0:
        raise Interrupted(signum)


def _main_thread():
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def handled():
    """SIGINT and SIGTERM request a stop during the block (main thread; elsewhere nothing changes).

    Yields True if this block installed the handlers.  Nested blocks keep the outermost one's
    handlers; the outermost block restores the previous handlers and clears the request at its end.
    A signal while the handlers are installed or restored cannot leave them half done: SIGINT is
    installed last and restored last, and the bookkeeping is done whatever a handler raises then (a
    second Ctrl-C there left a request that stopped every later simulation of the process).
    """
    if not _main_thread() or _previous[0] is not None:
        yield False
        return
    order = sorted(SIGNALS, key=lambda s: s == signal.SIGINT)  # SIGINT last
    previous = {}
    _previous[0] = previous
    try:
        for s in order:
            previous[s] = signal.getsignal(s)
            signal.signal(s, _handler)
    except ValueError:  # not the main interpreter
        _restore(previous)
        yield False
        return
    except BaseException:
        _restore(previous)
        raise
    try:
        yield True
    finally:
        _restore(previous)


def _restore(previous):
    """Put back the handlers ``previous`` (SIGINT last) and forget the request, even if a handler raises."""
    try:
        for s in sorted(previous, key=lambda s: s == signal.SIGINT):
            signal.signal(s, previous[s])
    finally:
        _previous[0] = None
        clear()


@contextlib.contextmanager
def deferred(raise_at_end=True):
    """A signal during the block only sets the request; the block's code checks :func:`requested`.

    When the block installed the handlers itself (a library call on its own, such as
    :func:`auvsim.simulate` in a notebook), the request ends with it: the caller returns what it has.
    Inside a caller's :func:`handled` block (the command line), the outermost deferred block raises
    :class:`Interrupted` at its end if a stop is pending, so that a caller not written for partial
    results (a reproduction of many runs) stops there; ``raise_at_end=False`` is for callers that
    check :func:`requested` and save what they have.
    """
    with handled() as installed:
        main = _main_thread()
        _depth[0] += main
        try:
            yield
        finally:
            _depth[0] -= main
        if raise_at_end and main and not installed and _depth[0] == 0:
            check()


def worker_init(shared_event):
    """Initialiser of a process pool's workers: their stop request is ``shared_event`` (set by the
    coordinating process), and Ctrl-C at the terminal, which reaches them too, only sets it."""
    _shared[0] = shared_event
    _depth[0] = 1  # for good: a worker never raises on a signal
    _previous[0] = {}  # and keeps this handler: handled() installs nothing in it
    signal.signal(signal.SIGINT, lambda signum, frame: shared_event.set())


def stop(token):
    """Tell the tasks running under ``token`` (:func:`scope`) in this process to stop."""
    _stopped.add(token)


@contextlib.contextmanager
def scope(token):
    """Run the block as a task of ``token``: :func:`requested` is true in it once ``stop(token)`` is called."""
    if token is None:
        yield
        return
    reset = _token.set(token)
    try:
        yield
    finally:
        _token.reset(reset)
