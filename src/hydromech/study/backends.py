"""Where the runs of a study execute: a pool of local worker processes (the default), this
process ('serial'), or a Dask cluster.

Every backend runs ``runner.execute`` on (key, point) pairs and yields its result dicts as the
runs finish.  The local pool gives each worker process its own pipe and knows which point each
worker holds, so a worker that dies (a crash inside the FMU's C code) or that must be killed (a
run past its timeout) costs that one point, recorded as 'crashed' or 'timeout', and is replaced.
On Dask the FMU file travels to every worker once (scattered with broadcast) and is written to
a local file once per worker process.
"""
from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
import pickle
import sys
import time
from collections import deque
from multiprocessing.connection import wait

from .runner import StudyError, execute, prepared_fmu, prepared_fmu_bytes

__all__ = ["make_backend", "LocalPool", "Serial", "Dask"]


def make_backend(backend, workers=None):
    """The backend object for run()'s ``backend`` argument."""
    if backend is None or backend == "local":
        return LocalPool(workers)
    if backend == "serial":
        return Serial()
    if hasattr(backend, "submit") and hasattr(backend, "scatter"):
        return Dask(backend, own=False)
    if hasattr(backend, "scheduler_address") or (isinstance(backend, str) and "://" in backend):
        try:
            from distributed import Client
        except ImportError:
            raise StudyError("study: the Dask backend needs dask.distributed: pip install "
                             "'hydromech[dask]'") from None
        return Dask(Client(backend), own=True)
    raise StudyError(f"study: backend must be 'local', 'serial', a dask.distributed Client or a "
                     f"scheduler address like 'tcp://host:8786', not {backend!r}")


def _dumps(spec) -> bytes:
    """The spec pickled for worker processes: plain pickle, or cloudpickle (if installed) for
    functions plain pickle cannot name (lambdas, closures)."""
    try:
        return pickle.dumps(spec)
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        try:
            import cloudpickle
        except ImportError:
            raise StudyError(f"study: the metric and experiment functions must be picklable "
                             f"to reach the worker processes ({exc}); define them at module "
                             f"level, or install cloudpickle") from None
        return cloudpickle.dumps(spec)


# ---- this process ----------------------------------------------------------------------------

class Serial:
    """Runs the points one after the other in this process (for debugging: breakpoints and
    tracebacks work; a crash in the FMU ends the study)."""

    def __init__(self):
        self._fmu = None

    def run(self, path, guid, spec, todo):
        fmu = self._fmu = prepared_fmu(path, guid)
        for key, point in todo:
            yield execute(fmu, spec, key, point)

    def close(self):
        """Close the FMU's hosts in this process (their folders are removed)."""
        if self._fmu is not None:
            self._fmu.close()


# ---- local worker processes --------------------------------------------------------------------

def _local_worker(conn, blob, environ):
    """Body of a local worker process: take the driver's environment (a fork server keeps the
    one it started with), build the task function once from the pickled ``setup`` (e.g.
    prepare the FMU), then run items until told to stop (None) or until the driver goes away
    (EOF)."""
    try:
        os.environ.clear()
        os.environ.update(environ)
        setup = pickle.loads(blob)
        task = setup()
    except BaseException as exc:                      # noqa: BLE001 - reported to the driver
        conn.send(("init-error", f"{type(exc).__name__}: {exc}"))
        return
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        conn.send(("result", task(msg[1])))


class _StudyTask:
    """The task of a study's worker: the FMU prepared once, then ``execute`` per point."""

    def __init__(self, path, guid, spec):
        self.path, self.guid, self.spec = path, guid, spec

    def __call__(self):
        fmu = prepared_fmu(self.path, self.guid)
        spec = self.spec
        return lambda key_point: execute(fmu, spec, *key_point)


class _Slot:
    def __init__(self, ctx, blob):
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_local_worker, args=(child, blob, dict(os.environ)),
                                daemon=True, name="hydromech-worker")
        self.proc.start()
        child.close()
        self.task = None           # (key, item) being run
        self.t0 = 0.0

    def signal_stop(self, kill=False):
        """Ask the worker to exit (or kill it, when it holds an unfinished run)."""
        if kill:
            self.proc.kill()
        else:
            try:
                self.conn.send(None)
            except (OSError, ValueError):
                pass

    def reap(self):
        self.proc.join(2.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(2.0)
        self.conn.close()


class LocalPool:
    """``workers`` processes on this machine (default: all cores): the one process pool of
    hydromech (studies run their points on it, the diagnosis its screening and fits).

    start_method: how they start; default 'forkserver' on Linux (a clean server process
    imports hydromech once, about a second for the first pool of this process, then forks
    every worker in milliseconds; safe when this process runs threads, e.g. a Dask client),
    'spawn' elsewhere (a fresh interpreter per worker).  Each worker has its own pipe and the
    pool knows which item each holds, so a worker that dies (a crash inside an FMU's C code)
    or that must be killed (past its timeout) costs that one item, and is replaced."""

    def __init__(self, workers=None, start_method=None, preload=()):
        self.workers = int(workers) if workers else (os.cpu_count() or 1)
        if self.workers < 1:
            raise StudyError(f"study: workers must be >= 1, got {workers}")
        self.start_method = start_method
        #: modules a fork server imports once for all its workers (when this pool starts it)
        self.preload = [__name__, *preload]
        self.slots = []

    def _context(self):
        method = self.start_method
        if method is None:
            method = "forkserver" if sys.platform.startswith("linux") else "spawn"
        ctx = mp.get_context(method)
        if method == "forkserver":
            ctx.set_forkserver_preload(self.preload)   # takes effect when the server starts
        return ctx

    def run(self, path, guid, spec, todo):
        """A study's points: yields their result dicts as they finish (a lost point as a
        'crashed' or 'timeout' record)."""
        hard = None if spec.timeout is None else 1.5 * spec.timeout + 10.0
        items = [(key, (key, point)) for key, point in todo]
        for key, status, payload, elapsed in self.imap(_StudyTask(path, guid, spec), items,
                                                       hard):
            yield payload if status == "ok" else self._lost(key, status, payload, elapsed)

    def imap(self, setup, items, timeout=None, hide_main=False):
        """Run ``items`` [(key, item)] on the workers: each worker calls ``setup()`` once
        (picklable; it returns the task function), then ``task(item)`` per item.  Yields
        (key, status, result or message, elapsed [s]) as items finish; status 'ok',
        'crashed' (the worker died) or 'timeout' (killed after ``timeout`` s).  hide_main:
        start the workers without the user's main script (for tasks that need only
        hydromech; a study's metric functions may live in that script)."""
        ctx = self._context()
        blob = _dumps(setup)
        queue = deque(items)
        hidden = _main_hidden if hide_main else _nothing
        with hidden():
            self.slots = [_Slot(ctx, blob) for _ in range(min(self.workers, len(queue)))]
        try:
            while True:
                for sl in self.slots:
                    if sl.task is None and queue:
                        sl.task, sl.t0 = queue.popleft(), time.perf_counter()
                        sl.conn.send(sl.task)
                busy = [sl for sl in self.slots if sl.task is not None]
                if not busy:
                    return
                ready = wait([sl.conn for sl in busy] + [sl.proc.sentinel for sl in busy],
                             timeout=0.5)
                for sl in busy:
                    dead, why = False, "crashed"
                    if sl.conn in ready:
                        try:
                            kind, payload = sl.conn.recv()
                        except (EOFError, OSError):
                            dead = True
                        else:
                            if kind == "init-error":
                                raise StudyError(f"study: a worker process could not start: "
                                                 f"{payload}")
                            key, sl.task = sl.task[0], None
                            yield key, "ok", payload, time.perf_counter() - sl.t0
                            continue
                    elif sl.proc.sentinel in ready:
                        dead = True
                    elif timeout is not None and time.perf_counter() - sl.t0 > timeout:
                        sl.proc.kill()
                        dead, why = True, "timeout"
                    if dead:
                        sl.proc.join(2.0)
                        code = sl.proc.exitcode
                        msg = ("" if why == "timeout" else
                               f"worker process died (exit code {code}"
                               + (f", signal {-code}" if code is not None and code < 0 else "")
                               + ")")
                        yield sl.task[0], why, msg, time.perf_counter() - sl.t0
                        sl.task = None
                        sl.conn.close()
                        i = self.slots.index(sl)
                        if queue:
                            with hidden():
                                self.slots[i] = _Slot(ctx, blob)
                        else:
                            del self.slots[i]
        finally:
            self.close()

    @staticmethod
    def _lost(key, status, message, elapsed):
        if status == "timeout":
            err = (f"timed out: the run did not stop and its worker was killed after "
                   f"{elapsed:.3g} s")
        else:
            err = f"{message} while running this point"
        return {"key": key, "status": status, "error": err, "elapsed_s": elapsed}

    def close(self):
        for sl in self.slots:
            sl.signal_stop(kill=sl.task is not None)
        for sl in self.slots:
            sl.reap()
        self.slots = []


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return None


class _main_hidden:
    """While workers start, the user's main script is hidden from them: the tasks need only
    hydromech (and what the setup pickles), and a script without an ``if __name__ ==
    "__main__"`` guard would otherwise run again in every spawned worker."""

    def __enter__(self):
        self.main = sys.modules.get("__main__")
        self.saved = {k: getattr(self.main, k) for k in ("__file__", "__spec__")
                      if self.main is not None and hasattr(self.main, k)}
        if "__file__" in self.saved:
            del self.main.__file__
        if "__spec__" in self.saved:
            self.main.__spec__ = None

    def __exit__(self, *exc):
        for k, v in self.saved.items():
            setattr(self.main, k, v)


# ---- Dask ------------------------------------------------------------------------------------

_SPECS: dict = {}


def _dask_task(fmu_bytes, sha256, name, spec_blob, spec_sha, key, point):
    """One run on a Dask worker; the FMU bytes and the pickled spec are the scattered copies
    held by the worker, unpickled once per worker process."""
    if spec_sha not in _SPECS:
        _SPECS[spec_sha] = pickle.loads(spec_blob)
    return execute(prepared_fmu_bytes(fmu_bytes, sha256, name), _SPECS[spec_sha], key, point)


class Dask:
    """Runs on a dask.distributed cluster through ``client``.  The FMU file's bytes and the
    pickled spec are scattered to every worker once (broadcast); each worker process writes
    the FMU to a local file once and keeps it for all its runs.  Functions from modules the
    workers cannot import travel by value once registered with
    ``cloudpickle.register_pickle_by_value(module)``; the workers need hydromech installed."""

    def __init__(self, client, own=False):
        self.client, self.own = client, own
        self.futures = []

    def run(self, path, guid, spec, todo):
        from distributed import as_completed

        with open(path, "rb") as fh:
            data = fh.read()
        sha = hashlib.sha256(data).hexdigest()
        name = os.path.basename(path)
        # cloudpickle, so that modules registered with register_pickle_by_value (scripts the
        # workers cannot import) travel with the functions
        import cloudpickle
        blob = cloudpickle.dumps(spec)
        spec_sha = hashlib.sha256(blob).hexdigest()
        fmu_f, spec_f = self.client.scatter([data, blob], broadcast=True, hash=False)
        keys = {}
        for key, point in todo:
            fut = self.client.submit(_dask_task, fmu_f, sha, name, spec_f, spec_sha, key,
                                     point, pure=False)
            keys[fut.key] = key
            self.futures.append(fut)
        t0 = time.perf_counter()
        try:
            for fut in as_completed(self.futures):
                try:
                    res = fut.result()
                except Exception as exc:          # noqa: BLE001 - e.g. KilledWorker
                    res = {"key": keys[fut.key], "status": "crashed",
                           "error": f"{type(exc).__name__}: {exc}",
                           "elapsed_s": time.perf_counter() - t0}
                fut.release()
                yield res
        finally:
            self.client.cancel(self.futures)
            self.futures = []
            for f in (fmu_f, spec_f):
                f.release()

    def close(self):
        if self.futures:
            self.client.cancel(self.futures)
            self.futures = []
        if self.own:
            self.client.close()
