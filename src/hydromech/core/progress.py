"""Progress bars for the long calls of hydromech (studies, the diagnosis, export/compile).

One implementation on top of tqdm (``tqdm.auto``: a text bar on a terminal, a widget in a
Jupyter notebook).  tqdm is optional: without it there is no bar and no error (one INFO
message on the ``hydromech.progress`` logger when a bar was asked for).

``progress`` arguments mean: True show a bar; False none; None show one when stderr is a
terminal or the code runs in a notebook kernel.
"""
from __future__ import annotations

import logging
import sys

__all__ = ["Progress", "wanted", "tqdm_class"]

log = logging.getLogger("hydromech.progress")
_TOLD = False


def tqdm_class():
    """tqdm.auto.tqdm, or None when tqdm is not installed."""
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm


def _in_notebook() -> bool:
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    try:
        shell = ipython.get_ipython()
    except Exception:           # noqa: BLE001 - an IPython without a shell
        return False
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


def wanted(enabled, stream=None) -> bool:
    """Whether a ``progress=enabled`` argument asks for a bar (None: when ``stream``, default
    stderr, is a terminal or this is a notebook kernel)."""
    if enabled is None:
        stream = stream if stream is not None else sys.stderr
        return bool(getattr(stream, "isatty", lambda: False)()) or _in_notebook()
    return bool(enabled)


class Progress:
    """A progress bar over ``total`` items (runs, fits, stages), or nothing.

    total: number of items; initial: items already done (a resumed study); enabled: see the
    module docstring; desc: the text before the bar; unit: what an item is called; stream:
    where a text bar goes (default stderr).  update() advances by items, ``failed=True`` counts
    a failure (shown in the bar's postfix); stage(text) names the item being worked on;
    ``bar(done, total, what)`` (calling the object) sets the position absolutely and starts
    a new bar when ``what`` or ``total`` changes (the diagnosis's screening and fitting
    rounds).  The elapsed time and the estimate of the time left are tqdm's.  Usable as a
    context manager; close() is idempotent."""

    def __init__(self, total=None, *, initial=0, enabled=None, desc=None, unit="it",
                 stream=None):
        global _TOLD
        self.total, self.done, self.failed = total, initial, 0
        self.desc, self.unit, self.stream = desc, unit, stream
        self._initial = initial
        self._bar = None
        self._what = None
        self._tqdm = None
        if wanted(enabled, stream) and (total is None or total > 0):
            self._tqdm = tqdm_class()
            if self._tqdm is None and not _TOLD:
                _TOLD = True
                log.info("progress bar requested but tqdm is not installed "
                         "(pip install tqdm); running without one")
        self.enabled = self._tqdm is not None
        if self.enabled and total is not None:
            self._open(total, desc, initial)

    def _open(self, total, desc, initial=0):
        self._close_bar()
        kw = dict(total=total, initial=initial, desc=desc, unit=self.unit,
                  file=self.stream if self.stream is not None else sys.stderr,
                  dynamic_ncols=True, leave=True)
        try:
            self._bar = self._tqdm(**kw)
        except ImportError:         # a notebook without ipywidgets: tqdm's text bar
            from tqdm.std import tqdm
            self._tqdm = tqdm
            self._bar = tqdm(**kw)

    def update(self, n: int = 1, *, failed: bool = False) -> None:
        """``n`` more items done (``failed``: they failed)."""
        self.done += n
        self.failed += n if failed else 0
        if self._bar is not None:
            if failed:
                self._bar.set_postfix_str(f"{self.failed} failed", refresh=False)
            self._bar.update(n)

    def stage(self, text: str) -> None:
        """Name the item now being worked on (shown after the description)."""
        if self._bar is not None:
            self._bar.set_description_str(f"{self.desc}: {text}" if self.desc else text)

    def __call__(self, done: int, total: int, what: str = "") -> None:
        """Absolute position: ``done`` of ``total`` items of the task ``what``."""
        if not self.enabled:
            return
        if self._bar is None or what != self._what or total != self._bar.total:
            self._what = what
            label = " ".join(x for x in (self.desc, what) if x) or None
            self._open(total, label)
        step = done - self._bar.n
        if step:
            self._bar.update(step)
        if done >= total:
            self._close_bar()

    def _close_bar(self):
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def close(self) -> None:
        """End the bar (it stays on screen)."""
        self._close_bar()
        self.enabled = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def as_progress(progress, total=None, **kwargs) -> Progress:
    """``progress`` when it is a Progress already, else a new Progress(total, enabled=progress,
    **kwargs)."""
    if isinstance(progress, Progress):
        return progress
    return Progress(total, enabled=progress, **kwargs)
