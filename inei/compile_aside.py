"""Compiling a kernel in another process while this one goes on: a first run on two cores.

numba compiles on one thread, behind a lock that the whole process shares. On an empty
cache, a first local render spends most of its time compiling two sets of kernels that do
not depend on each other: the visibility's and the shading's. :func:`compile_aside` starts
another process that compiles one kernel, for the types of the arguments it will be called
with, into numba's on-disk cache. This process goes on with the other kernels;
:func:`finish_side_compile`, before the kernel's first call, waits for the other process,
so that the call loads the kernel from the cache instead of compiling it.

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
    """A kernel being compiled in another process (``process``: a ``subprocess.Popen`` or a
    :class:`Fork`, either with ``poll()``, ``kill()`` and ``wait()``)."""

    def __init__(self, dispatcher, signature, process):
        self.dispatcher, self.signature, self.process = dispatcher, signature, process

    def wait(self, seconds: float = SIDE_COMPILE_SECONDS) -> bool:
        """Block until the other process has finished; True if it compiled the kernel.

        The wait is reported as a ``numba:compile`` event, so that a progress display says
        "compiling" while it lasts, as it would if this process compiled the kernel.
        After ``seconds``, or on an exception here (Ctrl-C), the other process is killed.
        """
        data = {"dispatcher": self.dispatcher, "args": self.signature, "return_type": None}
        with event.trigger_event("numba:compile", data=data):
            deadline = time.monotonic() + seconds
            try:
                while self.process.poll() is None and time.monotonic() < deadline:
                    time.sleep(POLL_SECONDS)
            finally:
                if self.process.poll() is None:
                    self.process.kill()
                    self.process.wait()
        return self.process.poll() == 0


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


def compile_aside(dispatcher, arguments, fork: bool = FORK) -> None:
    """Start compiling ``dispatcher`` for the types of ``arguments`` in another process,
    unless that would not help (see the module's docstring). ``fork`` False starts a new
    interpreter instead of a fork, as on systems other than Linux.

    Call :func:`finish_side_compile` before the dispatcher's first call with such arguments.
    """
    if dispatcher in _started:
        return
    signature = signature_of(dispatcher, arguments)
    if signature in dispatcher.overloads or cached_on_disk(dispatcher, signature):
        return
    try:
        side = _forked(dispatcher, signature) if fork else _spawned(dispatcher, signature)
    except (OSError, ValueError, pickle.PicklingError):
        return                     # compiled here instead
    _started[dispatcher] = side


def finish_side_compile(dispatcher) -> None:
    """Wait for the other process compiling ``dispatcher``, if one was started (at once otherwise)."""
    side = _started.pop(dispatcher, None)
    if side is not None:
        side.wait()


def _forked(dispatcher, signature) -> SideCompile:
    # numba loads its typing and lowering registries on its first compile (most of a second):
    # done here, before the fork, this process and the child both start with them loaded.
    dispatcher.typingctx.refresh()
    dispatcher.targetctx.refresh()
    # Holding numba's lock, no other thread of this process is compiling as it forks: the
    # child gets the compiler in a usable state (the threads themselves do not follow).
    with global_compiler_lock, warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)   # Python 3.12+: a fork with threads running
        pid = os.fork()
    if pid == 0:
        _compile_in_child(dispatcher, signature)
    return SideCompile(dispatcher, signature, Fork(pid))


def _compile_in_child(dispatcher, signature) -> None:
    """The forked process: compile into the cache and leave, running none of the parent's
    exit handlers and writing nothing to its streams."""
    status = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_DFL)        # Ctrl-C ends it with the parent
        quiet = os.open(os.devnull, os.O_RDWR)
        os.dup2(quiet, 1)
        os.dup2(quiet, 2)
        sys.stdout = sys.stderr = open(os.devnull, "w")    # not the parent's stream objects and their locks
        dispatcher.compile(signature)
        status = 0
    finally:
        os._exit(status)


def _spawned(dispatcher, signature) -> SideCompile:
    function = dispatcher.py_func
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [PACKAGE_PARENT] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    process = subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=environment)
    with process.stdin:
        pickle.dump((function.__module__, function.__qualname__, signature), process.stdin)
    return SideCompile(dispatcher, signature, process)


def main() -> None:
    """A new interpreter's side: compile the kernel named on stdin into the cache, then exit."""
    module, name, signature = pickle.load(sys.stdin.buffer)
    dispatcher = import_module(module)
    for part in name.split("."):
        dispatcher = getattr(dispatcher, part)
    dispatcher.compile(signature)


if __name__ == "__main__":
    main()
