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

    def run(self, path, guid, spec, todo):
        fmu = prepared_fmu(path, guid)
        for key, point in todo:
            yield execute(fmu, spec, key, point)

    def close(self):
        pass


# ---- local worker processes --------------------------------------------------------------------

def _local_worker(conn, path, guid, blob, environ):
    """Body of a local worker process: take the driver's environment (a fork server keeps the
    one it started with), prepare the FMU once, then run points until told to stop (None) or
    until the driver goes away (EOF)."""
    try:
        os.environ.clear()
        os.environ.update(environ)
        spec = pickle.loads(blob)
        fmu = prepared_fmu(path, guid)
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
        key, point = msg
        conn.send(("result", execute(fmu, spec, key, point)))


class _Slot:
    def __init__(self, ctx, path, guid, blob):
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_local_worker,
                                args=(child, path, guid, blob, dict(os.environ)),
                                daemon=True, name="hydromech-study-worker")
        self.proc.start()
        child.close()
        self.task = None           # (key, point) being run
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
    """``workers`` processes on this machine (default: all cores).

    start_method: how they start; default 'forkserver' on Linux (a clean server process
    imports hydromech once, about a second for the first pool of this process, then forks
    every worker in milliseconds; safe when this process runs threads, e.g. a Dask client),
    'spawn' elsewhere (a fresh interpreter per worker)."""

    def __init__(self, workers=None, start_method=None):
        self.workers = int(workers) if workers else (os.cpu_count() or 1)
        if self.workers < 1:
            raise StudyError(f"study: workers must be >= 1, got {workers}")
        self.start_method = start_method
        self.slots = []

    def _context(self):
        method = self.start_method
        if method is None:
            method = "forkserver" if sys.platform.startswith("linux") else "spawn"
        ctx = mp.get_context(method)
        if method == "forkserver":
            ctx.set_forkserver_preload([__name__])     # takes effect when the server starts
        return ctx

    def run(self, path, guid, spec, todo):
        ctx = self._context()
        blob = _dumps(spec)
        queue = deque(todo)
        hard = None if spec.timeout is None else 1.5 * spec.timeout + 10.0
        self.slots = [_Slot(ctx, path, guid, blob) for _ in range(min(self.workers, len(queue)))]
        try:
            while True:
                for s in self.slots:
                    if s.task is None and queue:
                        s.task, s.t0 = queue.popleft(), time.perf_counter()
                        s.conn.send(s.task)
                busy = [s for s in self.slots if s.task is not None]
                if not busy:
                    return
                ready = wait([s.conn for s in busy] + [s.proc.sentinel for s in busy],
                             timeout=0.5)
                for s in busy:
                    dead, why = False, ""
                    if s.conn in ready:
                        try:
                            kind, payload = s.conn.recv()
                        except (EOFError, OSError):
                            dead = True
                        else:
                            if kind == "init-error":
                                raise StudyError(f"study: a worker process could not start: "
                                                 f"{payload}")
                            s.task = None
                            yield payload
                            continue
                    elif s.proc.sentinel in ready:
                        dead = True
                    elif hard is not None and time.perf_counter() - s.t0 > hard:
                        s.proc.kill()
                        dead, why = True, "timeout"
                    if dead:
                        s.proc.join(2.0)
                        yield self._lost(s, why)
                        s.conn.close()
                        i = self.slots.index(s)
                        if queue:
                            self.slots[i] = _Slot(ctx, path, guid, blob)
                        else:
                            del self.slots[i]
        finally:
            self.close()

    @staticmethod
    def _lost(slot, why):
        key, _ = slot.task
        elapsed = time.perf_counter() - slot.t0
        if why == "timeout":
            err = (f"timed out: the run did not stop and its worker was killed after "
                   f"{elapsed:.3g} s")
            status = "timeout"
        else:
            code = slot.proc.exitcode
            err = (f"worker process died (exit code {code}"
                   + (f", signal {-code}" if code is not None and code < 0 else "")
                   + ") while running this point")
            status = "crashed"
        return {"key": key, "status": status, "error": err, "elapsed_s": elapsed}

    def close(self):
        for s in self.slots:
            s.signal_stop(kill=s.task is not None)
        for s in self.slots:
            s.reap()
        self.slots = []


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
