"""Compiling kernels in another process while this one goes on: a first run on two cores.

numba compiles on one thread, behind a lock that the whole process shares, so on an empty
cache a first render used one core of two. :func:`compile_aside` starts another process that
compiles some kernels, for the types of the arguments they will be called with, into numba's
on-disk cache, reporting each one it finishes through a pipe. This process goes on with the
other kernels; :func:`finish_side_compile`, before a kernel's first call, waits until the
other process has finished that kernel, so that the call loads it from the cache instead of
compiling it. :func:`~inei.workers.run_workers` waits so for the kernels it runs, and
``@inlined`` helpers for themselves, as they are about to compile.

The local model compiles its shading kernel aside while this process compiles the
rasteriser's; the path tracer its next-event estimation and BSDF sampling while this process
compiles the rest of its tile worker (docs/performance.md, "The first run").

On Linux the other process is a fork of this one, which starts at once. Elsewhere (fork is
unsafe on macOS and absent on Windows) it is a new interpreter that imports inei first.

It only starts that process when it would help: the kernel is cached on disk (``cache=True``,
a cache folder that numba can write), this process has not compiled it yet, and the cache
does not already hold it. Whatever goes wrong on that side (a failed fork, a full disk, a
killed process, one that takes too long) only means that this process compiles the kernel
itself, as it would have without this module.
"""
from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import time
import warnings
from importlib import import_module
from pathlib import Path
from typing import Optional

from numba.core import event
from numba.core.compiler_lock import global_compiler_lock

PACKAGE_PARENT = str(Path(__file__).resolve().parents[1])   # where a new interpreter imports inei from
FORK = sys.platform.startswith("linux") and hasattr(os, "fork")
SIDE_COMPILE_SECONDS = 300.0
"""How long a wait for the other process may last before this one compiles the kernel itself."""
POLL_SECONDS = 0.01

_started: dict = {}    # dispatcher -> SideCompile, until finish_side_compile


class SideCompile:
    """Kernels, ``[(dispatcher, signature), …]``, being compiled in that order by another process
    (``process``: a ``subprocess.Popen`` or a :class:`Fork`, either with ``poll()``, ``kill()``
    and ``wait()``), which writes one byte to a pipe as it finishes each: ``finished`` is the
    pipe's reading end (a file descriptor, closed here once the process has ended)."""

    def __init__(self, kernels, process, finished: int):
        self.kernels, self.process, self.finished = kernels, process, finished
        self.compiled = 0           # how many kernels the other process has reported
        os.set_blocking(finished, False)

    def _read_reports(self) -> None:
        if self.finished is None:
            return
        try:
            while report := os.read(self.finished, 64):
                self.compiled += len(report)
        except BlockingIOError:
            return                  # nothing more for now
        os.close(self.finished)     # the other end is closed: the process has ended
        self.finished = None

    def wait(self, dispatcher=None, seconds: float = SIDE_COMPILE_SECONDS) -> bool:
        """Block until the other process has compiled ``dispatcher`` (default: every kernel)
        or has ended; True if the kernel is in the cache.

        The wait is reported as a ``numba:compile`` event, so that a progress display says
        "compiling" while it lasts, as it would if this process compiled the kernels.
        After ``seconds``, or on an exception here (Ctrl-C), the other process is killed.
        """
        wanted = len(self.kernels) if dispatcher is None else \
            1 + [d for d, _ in self.kernels].index(dispatcher)

        def waiting() -> bool:
            self._read_reports()
            return self.compiled < wanted and self.process.poll() is None

        if waiting():
            data = {"dispatcher": self.kernels[wanted - 1][0], "args": self.kernels[wanted - 1][1], "return_type": None}
            with event.trigger_event("numba:compile", data=data):
                deadline = time.monotonic() + seconds
                try:
                    while waiting() and time.monotonic() < deadline:
                        time.sleep(POLL_SECONDS)
                finally:
                    if waiting():
                        self.process.kill()
                        self.process.wait()
        self._read_reports()
        if self.compiled == len(self.kernels) or self.process.poll() is not None:
            self.process.wait()     # it leaves right after its last report: reap it, close the pipe
            self._read_reports()
        return self.compiled >= wanted


class Fork:
    """A forked child process, seen as ``subprocess.Popen`` sees one (``poll``, ``kill``, ``wait``)."""

    def __init__(self, pid: int):
        self.pid, self.returncode = pid, None

    def poll(self) -> Optional[int]:
        if self.returncode is None:
            done, status = os.waitpid(self.pid, os.WNOHANG)
            if done:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            os.kill(self.pid, signal.SIGKILL)

    def wait(self) -> int:
        if self.returncode is None:
            self.returncode = os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])
        return self.returncode


def signature_of(dispatcher, arguments) -> tuple:
    """numba's argument types for ``arguments``, as the dispatcher itself would find them for a call."""
    return tuple(dispatcher.typeof_pyval(argument) for argument in arguments)


def cached_on_disk(dispatcher, signature) -> bool:
    """Whether numba's on-disk cache already holds ``dispatcher`` for ``signature`` (True when unsure)."""
    try:
        cache = dispatcher._cache
        if not getattr(cache, "_enabled", False):
            return True            # no cache (cache=False, or no folder numba can write): nothing to share
        key = cache._index_key(signature, dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:              # numba's cache internals changed: compile here, as without this module
        return True


def needs_compiling(dispatcher, arguments) -> bool:
    """Whether a call of ``dispatcher`` with ``arguments`` would compile it: neither this process
    nor the on-disk cache has it for their types."""
    return _uncompiled(dispatcher, signature_of(dispatcher, arguments))


def _uncompiled(dispatcher, signature) -> bool:
    return signature not in dispatcher.overloads and not cached_on_disk(dispatcher, signature)


def compile_aside(*calls, fork: bool = FORK) -> None:
    """Start compiling each ``(dispatcher, arguments)`` of ``calls``, in order, in one other
    process, for the types of the arguments; those that this process or the cache already
    has are left out, and nothing is started if none is left (see the module's docstring).
    ``fork`` False starts a new interpreter instead of a fork, as on systems other than Linux.

    Call :func:`finish_side_compile` before a dispatcher's first call with such arguments
    (``run_workers`` does so for its workers, ``@inlined`` helpers for themselves).
    """
    kernels = [(dispatcher, signature_of(dispatcher, arguments)) for dispatcher, arguments in calls
               if dispatcher not in _started]
    kernels = [(dispatcher, signature) for dispatcher, signature in kernels if _uncompiled(dispatcher, signature)]
    if not kernels:
        return
    try:
        side = _forked(kernels) if fork else _spawned(kernels)
    except (OSError, ValueError, pickle.PicklingError):
        return                     # compiled here instead
    for dispatcher, _ in kernels:
        _started[dispatcher] = side


def finish_side_compile(dispatcher) -> None:
    """Wait for the other process compiling ``dispatcher``, if one was started (at once otherwise)."""
    side = _started.pop(dispatcher, None)
    if side is not None:
        side.wait(dispatcher)


def _forked(kernels) -> SideCompile:
    # numba loads its typing and lowering registries on its first compile (most of a second):
    # done here, before the fork, this process and the child both start with them loaded.
    dispatcher = kernels[0][0]
    dispatcher.typingctx.refresh()
    dispatcher.targetctx.refresh()
    # Holding numba's lock, no other thread of this process is compiling as it forks: the
    # child gets the compiler in a usable state (the threads themselves do not follow).
    finished, report = os.pipe()
    with global_compiler_lock, warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)   # Python 3.12+: a fork with threads running
        pid = os.fork()
    if pid == 0:
        os.close(finished)
        _compile_in_child(kernels, report)
    os.close(report)
    return SideCompile(kernels, Fork(pid), finished)


def _compile_in_child(kernels, report: int) -> None:
    """The forked process: compile into the cache, one byte to ``report`` after each kernel, and
    leave, running none of the parent's exit handlers and writing nothing to its streams."""
    status = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_DFL)        # Ctrl-C ends it with the parent
        quiet = os.open(os.devnull, os.O_RDWR)
        os.dup2(quiet, 1)
        os.dup2(quiet, 2)
        sys.stdout = sys.stderr = open(os.devnull, "w")    # not the parent's stream objects and their locks
        for dispatcher, signature in kernels:
            dispatcher.compile(signature)
            os.write(report, b".")
        status = 0
    finally:
        os._exit(status)


def _spawned(kernels) -> SideCompile:
    names = [(d.py_func.__module__, d.py_func.__qualname__, signature) for d, signature in kernels]
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [PACKAGE_PARENT] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    finished, report = os.pipe()
    try:
        process = subprocess.Popen([sys.executable, "-m", __name__, str(report)], stdin=subprocess.PIPE,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=environment,
                                   pass_fds=(report,))
    except BaseException:
        os.close(finished)
        raise
    finally:
        os.close(report)
    with process.stdin:
        pickle.dump(names, process.stdin)
    return SideCompile(kernels, process, finished)


def main() -> None:
    """A new interpreter's side: compile the kernels named on stdin into the cache, with one
    byte to the file descriptor named by the first argument after each, then exit."""
    report = int(sys.argv[1])
    for module, name, signature in pickle.load(sys.stdin.buffer):
        dispatcher = import_module(module)
        for part in name.split("."):
            dispatcher = getattr(dispatcher, part)
        dispatcher.compile(signature)
        os.write(report, b".")


if __name__ == "__main__":
    main()
