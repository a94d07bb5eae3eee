"""A pool of worker processes, each stepping a row range of the robots in lock-step.

Transport: one shared-memory block holds every buffer of ``batch.buffer_spec``; the
parent writes actions into it, sends each worker a one-byte command over a pipe and
waits for all replies. A worker that dies is noticed through its process sentinel
within ``timeout_s`` and raises ``WorkerError`` naming it; workers ignore Ctrl-C (the
parent shuts them down), die quietly on SIGTERM, and exit by themselves when the parent
dies, even by SIGKILL (see ``_worker``).
``num_workers=0`` runs the same batch in-process on plain arrays.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import signal
import sys
import threading
import traceback
import weakref
from multiprocessing import connection, shared_memory

import numpy as np

from a1_softmix.envs.batch import BatchSpec, RobotBatch, allocate, buffer_spec
from a1_softmix.errors import RunError


class WorkerError(RunError):
    """A worker died, hung or raised; the message says which and why."""


def split_rows(n: int, k: int) -> list[tuple[int, int]]:
    """Split n robots into k contiguous, near-equal row ranges."""
    edges = np.linspace(0, n, k + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def _views(shm: shared_memory.SharedMemory, spec: BatchSpec) -> dict[str, np.ndarray]:
    out, offset = {}, 0
    for name, (shape, dtype) in buffer_spec(spec).items():
        dt = np.dtype(dtype)
        size = int(np.prod(shape)) * dt.itemsize
        out[name] = np.ndarray(shape, dtype=dt, buffer=shm.buf, offset=offset)
        offset += (size + 63) // 64 * 64  # keep every array cache-line aligned
    return out


def _nbytes(spec: BatchSpec) -> int:
    return sum(
        (int(np.prod(s)) * np.dtype(d).itemsize + 63) // 64 * 64 for s, d in buffer_spec(spec).values()
    )


# The parent's end of every pool pipe in this process. A forked worker inherits them all
# (its own included); held open there, they would keep its recv() from ever seeing EOF
# when the parent dies, so each worker closes its copies first thing.
_PARENT_ENDS: weakref.WeakSet = weakref.WeakSet()
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
    """Have the kernel SIGKILL this process when its parent dies (Linux; elsewhere the pipe's
    EOF alone ends an idle worker). Once, at start: nothing on the step path."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(0)


def _worker(conn, shm_name: str, spec: BatchSpec, lo: int, hi: int, parent_pid: int,
            pdeathsig: bool) -> None:
    # Ctrl-C reaches the whole process group: the parent saves and then shuts workers down.
    # SIGTERM (``timeout``, p.terminate()) ends a worker at once and quietly: the default
    # action, not the parent's KeyboardInterrupt handler inherited through fork (that printed
    # a traceback per worker), and not ignored (multiprocessing's atexit terminate()s and
    # then join()s daemon workers without a timeout).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for c in list(_PARENT_ENDS):
        c.close()
    if pdeathsig:
        _die_with_parent(parent_pid)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    shm = shared_memory.SharedMemory(name=shm_name)
    batch = None
    try:
        batch = RobotBatch(spec, lo, hi, _views(shm, spec))
        conn.send(("ok", None))
        while True:
            try:
                cmd = conn.recv()
            except (EOFError, OSError):  # the parent is gone
                break
            if cmd == "step":
                batch.step()
            elif cmd == "reset":
                batch.reset_all()
            elif cmd == "close":
                break
            conn.send(("ok", None))
    except Exception:  # report, then exit
        try:
            conn.send(("error", traceback.format_exc()))
        except (BrokenPipeError, OSError):
            pass
    finally:
        if batch is not None:
            batch.close()
        del batch
        try:
            shm.close()
        except BufferError:  # numpy views still alive; the OS frees the mapping at exit
            pass


class RobotPool:
    """All ``spec.num_total`` robots, split over ``num_workers`` processes."""

    def __init__(self, spec: BatchSpec, num_workers: int, timeout_s: float = 120.0):
        self.spec = spec
        self.num_workers = num_workers
        self.timeout_s = timeout_s
        self._procs: list[mp.Process] = []
        self._conns = []
        self._shm = None
        self._batch = None
        self._finalizer = None
        if num_workers == 0:
            self.buffers = allocate(spec)
            self._batch = RobotBatch(spec, 0, spec.num_total, self.buffers)
            return
        self._shm = shared_memory.SharedMemory(create=True, size=max(_nbytes(spec), 64))
        self.buffers = _views(self._shm, spec)
        # Registered before any worker starts (it sees the lists fill): a start that fails
        # half-way still stops the started workers and unlinks the shared memory.
        self._finalizer = weakref.finalize(self, _shutdown, self._procs, self._conns, self._shm)
        # fork: workers start in ~0.1 s and need no __main__ guard; they never touch
        # torch, and the parent holds no PyBullet client.
        ctx = mp.get_context("fork")
        # PR_SET_PDEATHSIG fires when the forking *thread* exits: only the main thread (which
        # lives as long as the process) may arm it; from another thread, EOF alone ends workers.
        pdeathsig = threading.current_thread() is threading.main_thread()
        for i, (lo, hi) in enumerate(split_rows(spec.num_total, num_workers)):
            parent, child = ctx.Pipe()
            _PARENT_ENDS.add(parent)
            p = ctx.Process(target=_worker, args=(child, self._shm.name, spec, lo, hi, os.getpid(), pdeathsig),
                            daemon=True, name=f"a1-worker-{i}")
            p.start()
            child.close()
            self._procs.append(p)
            self._conns.append(parent)
        self._wait_all("start")

    def _wait_all(self, what: str) -> None:
        pending = dict(enumerate(self._conns))
        while pending:
            ready = connection.wait(
                [c for c in pending.values()] + [self._procs[i].sentinel for i in pending], self.timeout_s
            )
            if not ready:
                self.close()
                raise WorkerError(f"pool: workers {sorted(pending)} gave no reply to '{what}' in {self.timeout_s:.0f} s")
            for i, c in list(pending.items()):
                proc = self._procs[i]
                if c in ready or c.poll():
                    try:
                        status, info = c.recv()
                    except (EOFError, OSError):
                        status, info = "died", None
                    if status == "ok":
                        del pending[i]
                        continue
                    proc.join(timeout=1)
                    detail = info.strip().splitlines()[-1] if info else f"exit code {proc.exitcode}"
                    self.close()
                    raise WorkerError(f"pool: worker {i} (pid {proc.pid}) failed during '{what}': {detail}")
                if proc.sentinel in ready:
                    proc.join(timeout=1)
                    code = proc.exitcode
                    self.close()
                    raise WorkerError(f"pool: worker {i} (pid {proc.pid}) died during '{what}' with exit code {code}")

    def _broadcast(self, cmd: str) -> None:
        if self._batch is not None:
            getattr(self._batch, {"step": "step", "reset": "reset_all"}[cmd])()
            return
        for c in self._conns:
            try:
                c.send(cmd)
            except (BrokenPipeError, OSError):
                pass  # the wait below names the dead worker
        self._wait_all(cmd)

    def reset(self) -> None:
        """Start a new episode for every robot."""
        self._broadcast("reset")

    def step(self) -> None:
        """Advance every robot by one policy step, reading ``buffers['action']``."""
        self._broadcast("step")

    @property
    def pids(self) -> list[int]:
        return [p.pid for p in self._procs]

    def close(self) -> None:
        if self._batch is not None:
            self._batch.close()
            self._batch = None
        if self._finalizer is not None:
            self._finalizer()  # runs once: later calls and garbage collection do nothing
            self._procs = []


def _shutdown(procs, conns, shm) -> None:
    for c in conns:
        try:
            c.send("close")
        except (BrokenPipeError, OSError):
            pass
    for p in procs:
        p.join(timeout=5)
        if p.is_alive():
            p.terminate()
            p.join(timeout=2)
        if p.is_alive():
            p.kill()
    for c in conns:
        c.close()
    try:
        shm.unlink()
    except FileNotFoundError:
        pass
    try:
        shm.close()
    except BufferError:  # the parent's numpy views still point into it
        pass
