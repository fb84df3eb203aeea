"""The fuzzing oracle: a warm worker process that runs cases, and the checks that judge them.

Python's start-up and numba's warm-up take seconds, so cases do not each get a process. One
long-lived worker (``python -m tests.fuzz.oracle``) imports inei once, renders a tiny scene
with every integrator, limits its own address space (``RLIMIT_AS``) and then takes cases over
a pipe. Each case runs in its own folder, under a per-case alarm and inei's memory budget,
through the same entry point as the ``inei`` console script (or through ``inei.render`` for
API cases). The worker answers with the exit status, everything written to stderr (Python's
and the C libraries' own file descriptor 2), the uncaught exception if any and whether the
image's pixels are finite. A case that outlives its alarm inside compiled code, or that kills
the worker (a segmentation fault, the address-space limit), is judged from outside and the
worker is started again. numba compiles the kernels of a family of scenes (lights, materials,
textures) the first time a case needs them; that time does not count against the case's alarm,
and the worker is given :data:`COMPILE_SECONDS` more before it is judged hung.

:func:`defects` holds the classes every case must pass: one line, exit status 2 or a
successful render with finite pixels, no output file left on refusal, no traceback, no hang
and bounded memory.
"""
from __future__ import annotations

import io
import os
import pickle
import re
import select
import shutil
import signal
import struct
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from tests.paths import EXAMPLES, ROOT

CASE_SECONDS = 5.0                # the alarm each case runs under (a tiny render takes milliseconds)
KILL_GRACE_SECONDS = 5.0          # then the worker is killed: the case hangs in compiled code
COMPILE_SECONDS = 180.0           # ... or later, if numba compiled kernels the case was the first to need
BUDGET_BYTES = 256 * 2**20        # inei's memory budget (inei.budget.memory_limit) in the worker: a
                                  # case big enough to be slow is big enough to be refused
ADDRESS_SPACE_HEADROOM = 3 * 2**30  # RLIMIT_AS: the warm worker's size plus this
REFUSED, RENDERED = 2, 0           # the exit statuses a case may end with
INTERRUPTED = 130                  # ... and a render stopped by Ctrl-C (which may write its partial image)
SECRET = "inei-fuzz-secret-3f9c1d"  # the first line of a file outside every case folder
SECRET_FILE = "secret.txt"         # written next to the case folders, so "../secret.txt" reaches it
TEMP_MARK = ".tmp"                 # in the names of the writers' temporary files


@dataclass
class Case:
    """One input to try: files for its folder, and a command line or an API call.

    ``description`` is the minimal reproduction a report prints; ``simpler`` gives cases
    with fewer mutations, tried by the long run to shrink a defect's reproduction.
    """
    category: str
    description: str
    files: dict[str, bytes] = field(default_factory=dict)
    args: Optional[list[str]] = None            # ``inei`` arguments, run in the case folder
    api: Optional[dict] = None                  # {"scene": path, "overrides": {...}} for inei.render
    output: Optional[str] = None                # the file a successful case must leave
    links: dict[str, str] = field(default_factory=dict)   # symlink name -> target
    fifos: tuple[str, ...] = ()
    folders: tuple[str, ...] = ()
    sparse: tuple[tuple[str, int], ...] = ()   # (name, size): files of zeros that take no disk space
    expected_exit: Optional[int] = None         # where only one status is right (Ctrl-C: 130)
    simpler: Callable[[], list["Case"]] = field(default=list, repr=False, compare=False)


@dataclass
class Outcome:
    """What happened to one case, as the worker and the case folder tell it."""
    case: Case
    exit_code: Optional[int]
    stderr: str
    exception: Optional[tuple[str, str]]       # (type, message) of an exception nothing caught
    finite: Optional[bool]                      # the written image's pixels; None without one
    seconds: float
    timed_out: bool = False
    died: Optional[int] = None                  # the signal that killed the worker
    memory_error: bool = False
    left: tuple[str, ...] = ()                  # files in the case folder that it did not start with
    changed: tuple[str, ...] = ()               # input files whose contents changed
    output_exists: bool = False                 # the case's output is a file when it ended


# The classes every case must pass. Each check returns None or a short defect class.

def no_hang(o: Outcome):
    if o.timed_out:
        return "hang (no answer before the per-case alarm)"


def no_crash(o: Outcome):
    if o.died is not None:
        return f"crash (worker killed by signal {o.died}: {signal.Signals(o.died).name})"


def bounded_memory(o: Outcome):
    if o.memory_error:
        return "memory bomb (MemoryError under the address-space limit)"


def no_traceback(o: Outcome):
    if o.exception is not None and not (o.timed_out or o.memory_error):
        kind, message = o.exception
        return f"traceback: {kind}: {_normalise(message)}"
    if "Traceback (most recent call last)" in o.stderr:
        return "traceback printed"


def exit_status(o: Outcome):
    if o.exception is not None or o.died is not None or o.timed_out:
        return None
    if o.case.expected_exit is not None and o.exit_code != o.case.expected_exit:
        return f"exit status {o.exit_code} where {o.case.expected_exit} is right: {_normalise(_first_line(o.stderr))}"
    if o.case.expected_exit is None and o.exit_code not in (REFUSED, RENDERED):
        return f"exit status {o.exit_code}: {_normalise(_first_line(o.stderr))}"


PYTHON_WARNING = re.compile(r"^(\S+\.py):\d+: (\w*Warning): ")


ONE_LINE_WARNING = "inei: warning: "


def _own_lines(stderr: str) -> list[str]:
    """stderr's lines without Python's warnings (each a ``file.py:N: Warning: ...`` line and its source line)."""
    lines, own = stderr.strip().splitlines(), []
    skip_source = False
    for line in lines:
        if PYTHON_WARNING.match(line):
            skip_source = True
        elif skip_source and line.startswith("  "):
            skip_source = False
        else:
            skip_source = False
            own.append(line)
    return own


def one_line(o: Outcome):
    """A refusal is one line; one-line warnings (``inei: warning: ...``) may come before it."""
    lines = [line for line in _own_lines(o.stderr) if not line.startswith(ONE_LINE_WARNING)]
    if o.exit_code in (REFUSED, INTERRUPTED) and len(lines) != 1:
        return f"refusal not one line: {_normalise(lines[0] if lines else '(nothing)', 60)}"


def no_python_warnings(o: Outcome):
    """The command line prints warnings as one line of its own (the API's callers get Python warnings)."""
    for line in o.stderr.splitlines() if o.case.args is not None else ():
        if match := PYTHON_WARNING.match(line):
            source = re.sub(r"^.*?(inei/|site-packages/)", r"\1", match.group(1))
            return f"Python warning printed: {match.group(2)} from {source}"


def no_output_left(o: Outcome):
    partial = o.exit_code == INTERRUPTED and o.case.output is not None  # the partial image, marked so
    left = [name for name in o.left if not (partial and name == o.case.output)]
    if o.exit_code != RENDERED and left:
        return f"file left on refusal: {_kind_of_name(left[0])}"
    temps = [name for name in o.left if TEMP_MARK in name]
    if temps:
        return "temporary file left"


def inputs_unchanged(o: Outcome):
    if o.changed:
        return f"input overwritten: {o.changed[0]}"


def output_written(o: Outcome):
    if o.exit_code == RENDERED and o.case.output is not None and o.case.args is not None and not o.exception:
        if not o.output_exists or o.case.output in o.changed:
            return "reports success but wrote no output"


def finite_pixels(o: Outcome):
    if o.exit_code == RENDERED and o.finite is False:
        return "non-finite pixels from a successful render"


def no_file_contents(o: Outcome):
    if SECRET in o.stderr:
        return "file contents leaked in a message"


CHECKS = (no_hang, no_crash, bounded_memory, no_traceback, exit_status, one_line, no_python_warnings,
          no_output_left, inputs_unchanged, output_written, finite_pixels, no_file_contents)


def defects(outcome: Outcome) -> list[str]:
    """The defect classes of one outcome; empty when it was refused cleanly or rendered."""
    return [found for check in CHECKS if (found := check(outcome)) is not None]


def _first_line(text: str) -> str:
    lines = text.strip().splitlines()
    return lines[0] if lines else ""


def _normalise(message: str, width: int = 90) -> str:
    """A message as a defect class: paths, numbers and long quotes replaced, cut short."""
    message = re.sub(r"(/[^\s:'\"]+)+", "PATH", message)
    message = re.sub(r"-?\d[\d_.e+-]*", "N", message)
    message = re.sub(r"'[^']{20,}'", "'…'", message)
    return message[:width]


def _kind_of_name(name: str) -> str:
    return "a temporary file" if TEMP_MARK in name else "the output"


def describe(outcome: Outcome) -> str:
    """One case's reproduction and what came of it, for a failure message."""
    found = defects(outcome) or ["clean"]
    return (f"[{outcome.case.category}] {outcome.case.description}\n    -> exit {outcome.exit_code}, "
            f"{'; '.join(found)}\n    stderr: {outcome.stderr.strip()[:300]!r}")


# The parent's side: a worker process, started again after a crash or a hang.

class Worker:
    """A warm inei process that runs cases one at a time (see the module docstring)."""

    def __init__(self, base: Path, case_seconds: float = CASE_SECONDS):
        self.base = Path(base)
        self.case_seconds = case_seconds
        self.process: Optional[subprocess.Popen] = None
        self.count = 0
        (self.base / SECRET_FILE).write_text(SECRET + "\nsecond line\n")

    def start(self):
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
                   NUMBA_NUM_THREADS="1", PYTHONWARNINGS="default")
        self.process = subprocess.Popen([sys.executable, "-m", "tests.fuzz.oracle"], cwd=ROOT, env=env,
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        if _receive(self.process.stdout, timeout=300) != "ready":
            raise RuntimeError("the fuzzing worker did not start")

    def close(self):
        if self.process is not None:
            self.process.kill()
            self.process.wait()
            self.process = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def run(self, case: Case) -> Outcome:
        if self.process is None or self.process.poll() is not None:
            self.start()
        self.count += 1
        folder = self.base / f"case-{self.count}"
        inputs = _prepare(folder, case)
        started = time.perf_counter()
        _send(self.process.stdin, {"folder": str(folder), "args": case.args, "api": case.api,
                                   "output": case.output, "seconds": self.case_seconds})
        reply = _receive(self.process.stdout,
                         timeout=self.case_seconds + min(KILL_GRACE_SECONDS, self.case_seconds) + COMPILE_SECONDS)
        seconds = time.perf_counter() - started
        if reply is None:  # hung in compiled code, or died
            died = self.process.poll()
            self.close()
            died = -died if died is not None and died < 0 else None
            reply = {"exit_code": None, "stderr": "", "exception": None, "finite": None,
                     "timed_out": died is None, "died": died}
        elif reply.get("timed_out") or reply.get("memory_error"):
            self.close()  # start afresh: the interrupted case may have left the process in a bad state
        left, changed = _compare(folder, inputs)
        outcome = Outcome(case=case, exit_code=reply["exit_code"], stderr=reply["stderr"],
                          exception=reply["exception"], finite=reply["finite"], seconds=seconds,
                          timed_out=reply.get("timed_out", False), died=reply.get("died"),
                          memory_error=reply.get("memory_error", False), left=left, changed=changed,
                          output_exists=case.output is not None and (folder / case.output).is_file())
        _remove(folder)
        return outcome


def _prepare(folder: Path, case: Case) -> dict[str, Optional[bytes]]:
    """Make the case's folder; its input files and their contents (None: not compared)."""
    folder.mkdir(parents=True)
    for name in case.folders:
        (folder / name).mkdir(parents=True, exist_ok=True)
    for name, data in case.files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
    for name, target in case.links.items():
        os.symlink(target, folder / name)
    for name in case.fifos:
        os.mkfifo(folder / name)
    for name, size in case.sparse:
        with open(folder / name, "wb") as sparse:
            sparse.truncate(size)
    return {**case.files, **{name: None for name, _ in case.sparse}}


def _compare(folder: Path, inputs: dict[str, bytes]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    left, changed = [], []
    for path in sorted(folder.rglob("*")):
        name = str(path.relative_to(folder))
        if path.is_symlink() or not path.is_file():
            continue
        if name not in inputs:
            left.append(name)
        elif inputs[name] is not None and path.read_bytes() != inputs[name]:
            changed.append(name)
    return tuple(left), tuple(changed)


def _remove(folder: Path):
    for path in [folder, *folder.rglob("*")]:
        if path.is_dir() and not path.is_symlink():
            path.chmod(0o700)
    shutil.rmtree(folder, ignore_errors=True)


def _send(stream, message):
    data = pickle.dumps(message)
    stream.write(struct.pack("<Q", len(data)) + data)
    stream.flush()


def _receive(stream, timeout: Optional[float] = None):
    """The next message, or None if the stream closed or ``timeout`` seconds passed."""
    deadline = None if timeout is None else time.monotonic() + timeout
    chunks, wanted, header = [], 8, None
    while wanted:
        if deadline is not None:
            ready, _, _ = select.select([stream], [], [], max(deadline - time.monotonic(), 0))
            if not ready:
                return None
        chunk = os.read(stream.fileno(), wanted)
        if not chunk:
            return None
        chunks.append(chunk)
        wanted -= len(chunk)
        if not wanted and header is None:
            header = struct.unpack("<Q", b"".join(chunks))[0]
            chunks, wanted = [], header
    return pickle.loads(b"".join(chunks))


# The worker's side.

class CaseTimeout(BaseException):
    """Raised by the per-case alarm (a BaseException, so that no ``except Exception`` hides it)."""


def _cli_entry():
    """What the ``inei`` console script calls."""
    from importlib.metadata import entry_points

    for entry in entry_points(group="console_scripts", name="inei"):
        return entry.load()
    from inei.cli import app
    return app


WARM_UP_SCENE = EXAMPLES / "cornell_box.toml"


def _warm_up():
    import warnings

    import inei

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for integrator in ("local", "whitted", "path", "ao"):
            for aovs in (False, True):
                inei.render(WARM_UP_SCENE, width=4, height=4, spp=1, integrator=integrator, aovs=aovs)


def _limit_address_space():
    import resource

    with open("/proc/self/status") as status:
        size_kib = next(int(line.split()[1]) for line in status if line.startswith("VmSize:"))
    limit = size_kib * 1024 + ADDRESS_SPACE_HEADROOM
    resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))


def _pixels_finite(path: str) -> Optional[bool]:
    import numpy as np

    if not os.path.isfile(path):
        return None
    suffix = Path(path).suffix.lower()
    if suffix == ".npy":
        return bool(np.isfinite(np.load(path, allow_pickle=False)).all())
    if suffix == ".exr":
        from inei.io.images import read_image
        return bool(np.isfinite(read_image(path)).all())
    return None


def _run_case(request: dict, entry) -> dict:
    import warnings

    import numpy as np

    from inei._numba_cache import watching_compiles
    from inei.budget import memory_limit
    from inei.errors import InputError

    reply = {"exit_code": None, "exception": None, "finite": None, "timed_out": False, "memory_error": False}
    folder = request["folder"]
    captured = io.StringIO()
    fd_capture = open(os.path.join(os.path.dirname(folder), ".stderr"), "w+b")
    saved_fd, saved_streams, saved_argv = os.dup(2), (sys.stdout, sys.stderr), sys.argv
    timed_out = []
    compiling = []      # numba compiling a kernel this case is the first to need: not the case's time

    def alarm(signum, frame):
        if compiling:
            signal.setitimer(signal.ITIMER_REAL, request["seconds"])
            return
        timed_out.append(True)
        raise CaseTimeout()

    os.chdir(folder)
    os.dup2(fd_capture.fileno(), 2)
    sys.stdout, sys.stderr = io.StringIO(), captured
    signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, request["seconds"])
    try:
        with warnings.catch_warnings(), memory_limit(BUDGET_BYTES), \
                watching_compiles(lambda: compiling.append(True), lambda seconds: compiling.clear()):
            warnings.simplefilter("always")
            if request["api"] is not None:
                import inei

                try:
                    result = inei.render(request["api"]["scene"], **request["api"]["overrides"])
                    reply["exit_code"] = RENDERED
                    reply["finite"] = bool(np.isfinite(result.image).all())
                except InputError as error:
                    print(f"inei: {error.line()}", file=sys.stderr)
                    reply["exit_code"] = REFUSED
            else:
                sys.argv = ["inei", *request["args"]]
                try:
                    entry()
                    reply["exit_code"] = 0
                except SystemExit as end:
                    code = end.code
                    reply["exit_code"] = code if isinstance(code, int) else (0 if code is None else 1)
                if reply["exit_code"] == RENDERED and request["output"]:
                    reply["finite"] = _pixels_finite(request["output"])
    except CaseTimeout:
        reply["timed_out"] = True
    except MemoryError as error:
        reply["memory_error"] = True
        reply["exception"] = ("MemoryError", str(error)[:200])
    except BaseException as error:  # noqa: BLE001 - every escape is what the oracle reports
        reply["exception"] = (type(error).__name__, str(error).splitlines()[0][:300] if str(error) else "")
        reply["timed_out"] = bool(timed_out)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        sys.stdout, sys.stderr = saved_streams
        sys.argv = saved_argv
        os.dup2(saved_fd, 2)
        os.close(saved_fd)
        os.chdir(ROOT)
    fd_capture.seek(0)
    native = fd_capture.read().decode("utf-8", "replace")
    fd_capture.close()
    reply["stderr"] = captured.getvalue() + native
    return reply


def serve():
    """The worker's loop: warm up, limit memory, then answer cases until stdin closes."""
    protocol_in = os.fdopen(os.dup(0), "rb")
    protocol_out = os.fdopen(os.dup(1), "wb")
    devnull = os.open(os.devnull, os.O_RDWR)
    os.dup2(devnull, 0)
    os.dup2(devnull, 1)  # stray prints cannot corrupt the protocol
    _warm_up()
    entry = _cli_entry()
    _limit_address_space()
    _send(protocol_out, "ready")
    while (request := _receive(protocol_in)) is not None:
        _send(protocol_out, _run_case(request, entry))


if __name__ == "__main__":
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 1000))
    serve()
