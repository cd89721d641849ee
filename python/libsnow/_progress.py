"""Progress reports and Ctrl-C for the long C stages (docs/conventions.md).

Every long call takes ``progress=``:

- ``None`` (default): shown when stderr is a terminal, else silent;
- ``False``: silent; ``True``: shown (a tqdm bar when tqdm is installed,
  else one line rewritten on stderr);
- a callable ``progress(stage, done, total)``, e.g. to feed a GUI.

The C library calls its ``snow_progress`` hook from the calling thread
between bands of work. The hook here forwards the report and, because it
runs Python code on the main thread, lets Python run its signal handlers:
Ctrl-C raises KeyboardInterrupt in the hook, the hook asks the stage to
stop, the stage returns leaving the scene consistent (see each stage), and
the call re-raises the KeyboardInterrupt. An exception raised by a
progress callable stops the stage the same way and is re-raised.
"""
import sys
import threading

from ._errors import check
from ._ffi import ffi, lib


class _TextBar:
    """The fallback display: "stage: done/total" rewritten on stderr."""

    def __init__(self):
        self.stage = None

    def __call__(self, stage, done, total):
        if stage != self.stage and self.stage is not None:
            sys.stderr.write("\n")
        self.stage = stage
        sys.stderr.write(f"\r{stage}: {done}/{total}")
        sys.stderr.flush()

    def close(self):
        if self.stage is not None:
            sys.stderr.write("\n")
            sys.stderr.flush()
        self.stage = None


class _TqdmBars:
    """One tqdm bar per stage."""

    def __init__(self, tqdm):
        self.tqdm, self.bar, self.stage = tqdm, None, None

    def __call__(self, stage, done, total):
        if stage != self.stage:
            self.close()
            self.stage, self.bar = stage, self.tqdm(total=total, desc=stage, leave=False)
        self.bar.update(done - self.bar.n)
        if done == total:
            self.bar.refresh()   # update() may skip the last draw (mininterval)

    def close(self):
        if self.bar is not None:
            self.bar.close()
        self.bar, self.stage = None, None


def _display(progress):
    """The callable that shows `progress`, or None."""
    if progress is None:
        progress = sys.stderr is not None and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    if progress is False:
        return None
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return _TextBar()
        return _TqdmBars(tqdm)
    if callable(progress):
        return progress
    raise TypeError(f"progress must be None, True, False or a callable (stage, done, total), not {progress!r}")


def _signal_point():
    """An empty Python call: entering it lets the interpreter run pending
    signal handlers (SIGINT raises KeyboardInterrupt here)."""


class Progress:
    """One long call's hook: ``def.progress = p.hook``; then ``p.check(rc)``.

    Use as a context manager so a display is closed however the call ends.
    """

    def __init__(self, progress):
        self._show = _display(progress)
        self.error = None
        self._handle = ffi.new_handle(self)
        self.hook = ffi.new("snow_progress *")
        self.hook.fn = lib._snow_progress_py
        self.hook.user = self._handle

    def report(self, stage, done, total):
        """What the C hook does; returns 1 to ask the stage to stop."""
        if self.error is not None:
            return 1
        try:
            if self._show is not None:
                self._show(stage, int(done), int(total))
            _signal_point()
        except BaseException as e:  # KeyboardInterrupt, or whatever the callable raised
            self.error = e
            return 1
        return 0

    def raise_if_stopped(self):
        """Re-raises what stopped the stage (KeyboardInterrupt, ...), if anything did."""
        if self.error is None:
            self.error = getattr(_entry, "error", None)
        _entry.error = None
        if self.error is not None:
            error, self.error = self.error, None
            raise error

    def check(self, rc):
        """check(rc), except that a stage stopped by the hook re-raises what stopped it."""
        self.raise_if_stopped()
        check(rc)

    def close(self):
        close = getattr(self._show, "close", None)
        if close is not None and self._show.__class__ in (_TextBar, _TqdmBars):
            close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


# A signal can be handled on entering the hook itself, before report()'s
# try block: onerror keeps that exception for raise_if_stopped (hooks run on
# the calling thread only, so a thread-local slot is the stage's own).
_entry = threading.local()


def _entry_error(exc_type, exc_value, traceback):
    _entry.error = exc_value
    return 1


@ffi.def_extern(onerror=_entry_error)
def _snow_progress_py(user, stage, done, total):
    return ffi.from_handle(user).report(ffi.string(stage).decode("utf-8", "replace"), done, total)
