"""The ``inei`` command line: argument parsing and reporting only; the work is in :mod:`inei.api`.

Every command runs inside one handler (:func:`guarded`), so whatever happens ends with one
line on stderr and a documented exit status:

======  ===========================================================================
status  meaning
======  ===========================================================================
0       done
1       an internal error (a bug): one line naming the file; ``inei --debug`` adds the traceback
2       bad input (:class:`inei.InputError`), including outputs that cannot be written
130     interrupted (Ctrl-C); also a render that stopped early but wrote its partial image
143     terminated (SIGTERM, see :mod:`inei.__main__`)
======  ===========================================================================

Warnings are one line each too: ``inei: warning: FILE: field: problem``; they never change
the image. ``--quiet`` hides them and ``--strict`` makes inei's own warnings errors (exit 2).

Choices are enums (listed in ``--help``, matched case-insensitively), so a wrong value is
refused by the parser with the flag as typed: ``Invalid value for '--specular'``.
"""
from __future__ import annotations

import functools
import math
import sys
import threading
import time
import traceback
import warnings
from contextvars import ContextVar
from enum import Enum
from pathlib import Path
from typing import Callable, Optional

import typer
from rich.console import Console
from rich.progress import (BarColumn, Progress, SpinnerColumn, TaskProgressColumn, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)

from . import interrupts
from .errors import InputError, is_inei_warning, warning_line
from .denoise import available as denoiser_available


# The parser's error for a refused command line (click's UsageError; typer re-exports its BadParameter,
# and from typer 0.20 on the parser is typer's own copy of click, so the class is found through it).
UsageError = typer.BadParameter.__bases__[0]


class OneLineUsageError(UsageError):
    """A command line the parser refuses, shown as one line: ``inei: Invalid value for '--specular': ...``."""

    def show(self, file=None) -> None:
        # Some typer versions convert through pydantic, which prefixes its own "Value error, "
        say(f"inei: {self.format_message().replace(': Value error, ', ': ')}")


class OneLineErrors(typer.core.TyperGroup):
    """The command group whose commands report a refused option on one line (exit status 2), like bad input."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except OneLineUsageError:
            raise
        except UsageError as error:
            raise OneLineUsageError(error.format_message(), error.ctx) from None


app = typer.Typer(cls=OneLineErrors, add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  pretty_exceptions_enable=False,
                  context_settings={"help_option_names": ["-h", "--help"]},
                  help="inei (陰影): the classic illumination model, exactly, and a path tracer.")
stderr = Console(stderr=True)
PROGRESS_DELAY_SECONDS = 1.0
COMPILING_NOTE = "compiling kernels, first run only"
OUTPUT_SUFFIXES = (".png", ".jpg", ".jpeg", ".exr", ".npy")
DEFAULT_OUTPUT_SUFFIX = ".png"

EXIT_BUG = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130           # 128 + SIGINT, what a shell reports for Ctrl-C
BUG_MESSAGE_CHARACTERS = 200     # of an internal error's message, on its one line


def say(line: str) -> None:
    """One line on stderr, as written (no markup, no wrapping)."""
    stderr.print(line, markup=False, highlight=False, soft_wrap=True)


# --- choices ------------------------------------------------------------------------------
# The values are those inei.api.apply_overrides accepts (tests/test_cli.py holds them equal).

class Specular(str, Enum):
    blinn = "blinn"
    phong = "phong"


class Convention(str, Enum):
    lecture = "lecture"
    opengl = "opengl"


class Shading(str, Enum):
    phong = "phong"
    gouraud = "gouraud"
    flat = "flat"


class Integrator(str, Enum):
    local = "local"
    whitted = "whitted"
    path = "path"
    ao = "ao"


class Encoding(str, Enum):
    auto = "auto"
    clamp = "clamp"
    srgb = "srgb"


class BlinnMatch(str, Enum):
    none = "none"
    rule = "rule"
    fit = "fit"


class Sampling(str, Enum):
    uniform = "uniform"
    adaptive = "adaptive"


class LobeMatch(str, Enum):
    rule = "rule"
    fit = "fit"


class Tonemap(str, Enum):
    clamp = "clamp"
    reinhard = "reinhard"
    aces = "aces"


class Difference(str, Enum):
    rms = "rms"
    luminance = "luminance"


def value_of(choice: Optional[Enum]) -> Optional[str]:
    """The plain string of a choice (None stays None)."""
    return None if choice is None else choice.value


# Set by ``inei --debug`` (the app's callback runs before every command, so each run sets it).
_debug: ContextVar[bool] = ContextVar("inei_cli_debug", default=False)
# Set by each command's ``--quiet`` and ``--strict`` (consumed by guarded).
_quiet: ContextVar[bool] = ContextVar("inei_cli_quiet", default=False)
_strict: ContextVar[bool] = ContextVar("inei_cli_strict", default=False)


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """:func:`warnings.showwarning` for the CLI: every warning as one line on stderr.

    ``--quiet`` shows none; ``--strict`` turns inei's own warnings into an InputError (exit 2).
    """
    if _strict.get() and is_inei_warning(category, filename):
        raise InputError(None, None, " ".join(str(message).splitlines()) + " (an error under --strict)")
    if not _quiet.get():
        say(warning_line(message))


def bug_line(error: BaseException, doing: str) -> str:
    """``inei: internal error while rendering scene.toml: ZeroDivisionError: ... (a bug; ...)``."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    message = lines[0][:BUG_MESSAGE_CHARACTERS] if lines else ""
    what = f"{type(error).__name__}: {message}" if message else type(error).__name__
    return f"inei: internal error while {doing}: {what} (a bug; rerun with inei --debug for the traceback)"


def guarded(doing: str) -> Callable:
    """Run a command inside the one handler; ``doing`` names its work and file ("rendering {scene}").

    InputError: its one line, exit 2. Ctrl-C (also during imports and compiles inside the
    command): one line, exit 130. Any other exception is a bug: one line naming the file,
    exit 1, and the traceback only with ``--debug``. Warnings are shown as one line each;
    a command's ``quiet`` and ``strict`` options (:data:`QuietOption`, :data:`StrictOption`)
    are consumed here and never reach its body.
    """
    def decorate(command: Callable) -> Callable:
        @functools.wraps(command)
        def run(**arguments):
            _quiet.set(bool(arguments.pop("quiet", False)))
            _strict.set(bool(arguments.pop("strict", False)))
            with warnings.catch_warnings():
                warnings.showwarning = show_warning
                try:
                    returned = command(**arguments)
                    if interrupts.requested():   # pressed while a C callback ran, and swallowed there
                        raise KeyboardInterrupt
                    return returned
                except InputError as error:
                    say(f"inei: {error.line()}")
                    raise typer.Exit(EXIT_BAD_INPUT)
                except KeyboardInterrupt:
                    say("inei: interrupted")
                    raise typer.Exit(EXIT_INTERRUPTED)
                except (typer.Exit, typer.Abort, typer.TyperException):
                    raise
                except Exception as error:
                    if _debug.get():
                        traceback.print_exception(error, file=sys.stderr)
                    say(bug_line(error, doing.format(**arguments)))
                    raise typer.Exit(EXIT_BUG)
        return run
    return decorate


def show_version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"inei {__version__}")
        raise typer.Exit()


@app.callback()
def options(debug: bool = typer.Option(False, "--debug", envvar="INEI_DEBUG",
                                       help="Print the traceback of an internal error (a bug)."),
            version: bool = typer.Option(False, "--version", callback=show_version, is_eager=True,
                                         help="Print inei's version and exit.")):
    """inei (陰影): the classic illumination model, exactly, and a path tracer."""
    _debug.set(debug)


def memory_limit_from(max_memory: Optional[str]):
    """The :func:`inei.budget.memory_limit` block for ``--max-memory`` (the default limit when not given)."""
    from .budget import memory_limit, parse_size as parse_memory_size

    return memory_limit(parse_memory_size(max_memory, "--max-memory") if max_memory is not None else None)


def saved(write: Callable[[], object], path: Path, option: str):
    """Run ``write`` (an atomic write of ``path``); a file-system failure is one InputError line."""
    try:
        return write()
    except OSError as error:
        raise InputError(path, option, f"cannot write: {error.strerror or type(error).__name__}") from None


class DelayedProgress:
    """A progress bar that appears once a render has taken longer than about a second.

    It appears at once, with :data:`COMPILING_NOTE`, while numba compiles kernels (a first
    run, or the first after an update), and a line at the end says how long compiling took.
    """

    def __init__(self, description: str, pixels: int = 0, delay: float = PROGRESS_DELAY_SECONDS):
        """``pixels`` > 0 shows a samples-per-second rate (progress counted in samples per pixel)."""
        self.description, self.pixels, self.delay = description, pixels, delay
        self.done, self.total = 0, None
        self.started = time.perf_counter()
        self.compile_seconds = 0.0
        self._lock = threading.RLock()
        self._progress = None
        self._task = None
        self._timer = threading.Timer(delay, self._show)
        self._timer.daemon = True
        self._compiles = None

    def __enter__(self):
        from ._numba_cache import watching_compiles

        self._timer.start()
        self._compiles = watching_compiles(self._compile_started, self._compile_finished)
        self._compiles.__enter__()
        return self

    def _show(self):
        with self._lock:
            if self._progress is not None or not stderr.is_terminal:
                return       # shown already, or ended; nothing to draw on in a log (the end line says it all)
            self._progress = Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(),
                                      TaskProgressColumn(), TextColumn("{task.fields[rate]}"), TimeElapsedColumn(),
                                      TextColumn("ETA"), TimeRemainingColumn(), console=stderr, transient=True)
            self._progress.start()
            self._task = self._progress.add_task(self.description, total=self.total, completed=self.done, rate="")

    def _compile_started(self):
        with self._lock:
            self._show()
            if self._progress not in (None, True):
                self._progress.update(self._task, description=COMPILING_NOTE)

    def _compile_finished(self, seconds: float):
        with self._lock:
            self.compile_seconds += seconds
            if self._progress not in (None, True):
                self._progress.update(self._task, description=self.description)

    def __call__(self, done, total=None):
        with self._lock:
            self.done, self.total = done, total
            if self._progress not in (None, True):
                elapsed = max(time.perf_counter() - self.started, 1e-9)
                rate = f"{done * self.pixels / elapsed / 1e6:.2f} M samples/s" if done and self.pixels else ""
                self._progress.update(self._task, completed=done, total=total, rate=rate)

    def __exit__(self, *exc):
        self._timer.cancel()
        self._compiles.__exit__(*exc)
        with self._lock:
            if self._progress not in (None, True):
                self._progress.stop()
            self._progress = True  # never show after the end
        if self.compile_seconds > 0 and exc[0] is None and not interrupts.requested():
            say(f"compiled kernels in {self.compile_seconds:.1f} s (first run only: they are kept for later runs)")


def parse_image_size(size: Optional[str]) -> tuple[Optional[int], Optional[int]]:
    if size is None:
        return None, None
    try:
        width, height = (int(part) for part in size.lower().split("x"))
    except ValueError:
        raise InputError(None, "--size", f"must look like 640x480, got {size!r}") from None
    if width < 1 or height < 1:
        raise InputError(None, "--size", f"must be positive, got {size!r}")
    return width, height


def parse_pixel(pixel: str) -> tuple[int, int]:
    try:
        x, y = (int(part) for part in pixel.split(","))
    except ValueError:
        raise InputError(None, "--pixel", f"must look like X,Y, got {pixel!r}") from None
    return x, y


def choice(help: str, *names: str):
    """An optional enum option, matched case-insensitively; ``--help`` lists its values."""
    return typer.Option(None, *names, help=help, case_sensitive=False)


SpecularOption = choice("Highlight model for every material: blinn (N·H) or phong (R·V).")
ConventionOption = choice("lecture (the lecture's equation) or opengl (OpenGL 2.1 fixed-function).")
ShadingOption = choice("phong (per pixel), gouraud (per vertex) or flat (per face).")
IntegratorOption = choice("local (the lecture's model), whitted (shadows, mirrors, glass), path or ao.")
BlinnMatchOption = choice("Blinn-Phong's exponent: none (as written), rule (4 K_shi) or fit.")
SamplingOption = choice("uniform (spp in every pixel) or adaptive (the same total shared out by each pixel's "
                        "noise; path, whitted, ao).")
SizeOption = typer.Option(None, help="Image size WIDTHxHEIGHT, e.g. 640x480.")
SppOption = typer.Option(None, help="Samples per pixel (antialiasing; path tracer samples).")
MaxMemoryOption = typer.Option(None, "--max-memory", metavar="SIZE",
                               help="Refuse allocations past SIZE (e.g. 2GiB); default half the physical memory.")
QuietOption = typer.Option(False, "--quiet", "-q", help="Show no warnings.")
StrictOption = typer.Option(False, "--strict", help="Make inei's warnings errors (exit status 2).")


def default_output(scene: Path) -> Path:
    """``-o`` when not given: the scene's name with .png, in the current folder."""
    return Path(scene.stem + DEFAULT_OUTPUT_SUFFIX)


@app.command()
@guarded("rendering {scene}")
def render(
    scene: Path = typer.Argument(..., help="Scene file (TOML, or glTF), or a mesh file (OBJ, PLY, STL) for a quick look."),
    output: Optional[Path] = typer.Option(
        None, "-o", "--output",
        help="Output image: .png or .jpg (8-bit, settings in the metadata), .exr (float, with AOVs) or .npy; "
             "default: the scene's name with .png, in the current folder; missing folders are created."),
    size: Optional[str] = SizeOption,
    spp: Optional[int] = SppOption,
    specular: Optional[Specular] = SpecularOption,
    convention: Optional[Convention] = ConventionOption,
    shading: Optional[Shading] = ShadingOption,
    integrator: Optional[Integrator] = IntegratorOption,
    time_budget: Optional[float] = typer.Option(None, "--time", help="Seconds a progressive render may take."),
    seed: Optional[int] = typer.Option(None, help="Random seed of the path tracer."),
    sampling: Optional[Sampling] = SamplingOption,
    max_depth: Optional[int] = typer.Option(None, help="Maximum path depth (whitted, path)."),
    encoding: Optional[Encoding] = choice("8-bit encoding: clamp (OpenGL-like, no gamma), srgb, or auto "
                                          "(by the convention)."),
    exposure: float = typer.Option(0.0, help="Exposure in stops for .png/.jpg (+1 doubles every value)."),
    tonemap: Tonemap = typer.Option(Tonemap.clamp, case_sensitive=False,
                                    help="Tone curve for .png/.jpg: clamp (clip at 1), reinhard (x/(1+x)) or aces."),
    aov_dir: Optional[Path] = typer.Option(None, help="Also write every term buffer as DIR/NAME.exr."),
    blinn_match: Optional[BlinnMatch] = BlinnMatchOption,
    denoise: bool = typer.Option(False, "--denoise", help="A denoised preview (Open Image Denoise); the image as "
                                 "rendered is kept as the EXR's raw layer or NAME.raw.png."),
    max_memory: Optional[str] = MaxMemoryOption,
    scheduler: Optional[str] = typer.Option(None, help="Split the samples across a Dask cluster: tcp://HOST:PORT."),
    quiet: bool = QuietOption,
    strict: bool = StrictOption,
):
    """Render a scene file to an image; exit status 130 when Ctrl-C stopped it early (the partial image is written)."""
    from . import api
    from .io.files import check_output_file, check_output_folder

    output = output if output is not None else default_output(scene)
    if output.suffix.lower() not in OUTPUT_SUFFIXES:
        raise InputError(output, "-o", f"the suffix must be one of {', '.join(OUTPUT_SUFFIXES)}")
    if time_budget is not None and not (math.isfinite(time_budget) and time_budget > 0):
        raise InputError(None, "--time", f"must be a finite number of seconds > 0, got {time_budget}")
    if not math.isfinite(exposure):
        raise InputError(None, "--exposure", f"must be a finite number of stops, got {exposure}")
    if denoise and not denoiser_available():
        raise InputError(None, "--denoise", "needs Open Image Denoise: pip install pyoidn")
    width, height = parse_image_size(size)
    with memory_limit_from(max_memory), DelayedProgress(f"rendering {scene.name}") as progress:
        loaded = api.quick_look_scene(scene, width, height) if api.is_mesh_file(scene) else api.load_scene(scene)
        loaded = api.apply_overrides(loaded, width=width, height=height, spp=spp, specular=value_of(specular),
                                     convention=value_of(convention), shading=value_of(shading),
                                     integrator=value_of(integrator), seed=seed, max_depth=max_depth,
                                     encoding=value_of(encoding), blinn_match=value_of(blinn_match),
                                     sampling=value_of(sampling))
        # Outputs that cannot be written are found now, not after the render.
        check_output_file(output, "-o", inputs=[scene])
        if aov_dir is not None:
            check_output_folder(aov_dir, "--aov-dir")
        progress.pixels = loaded.camera.width * loaded.camera.height if loaded.settings.integrator != "local" else 0
        want_aovs = aov_dir is not None or output.suffix.lower() == ".exr"
        if scheduler is not None:
            from .batch.split import render_split

            if time_budget is not None:
                raise InputError(None, "--time", "a split render takes --spp, not a time budget")
            if denoise:
                raise InputError(None, "--denoise", "denoise the merged image of a split render with a later render")
            result = render_split(loaded, scheduler=scheduler, aovs=want_aovs)
        else:
            result = api.render(loaded, aovs=want_aovs, time_budget=time_budget, progress=progress, denoise=denoise)
    if result.interrupted and result.spp == 0:
        raise KeyboardInterrupt      # stopped before its first sample: no partial image to keep
    result.exposure, result.tonemap = exposure, tonemap.value
    saved(lambda: result.save(output), output, "-o")
    note = " (interrupted)" if result.interrupted else ""
    say(f"wrote {output} ({result.image.shape[1]}x{result.image.shape[0]}, {result.spp} spp, "
        f"{result.seconds:.2f} s){note}")
    if aov_dir is not None:
        written = saved(lambda: result.save_aovs(aov_dir), aov_dir, "--aov-dir")
        say(f"wrote {len(written)} term buffers to {aov_dir}")
    if result.interrupted:
        raise typer.Exit(EXIT_INTERRUPTED)


@app.command()
@guarded("explaining a pixel of {scene}")
def explain(
    scene: Path = typer.Argument(..., help="Scene file (TOML, or glTF)."),
    pixel: str = typer.Option(..., help="Pixel X,Y (column, row from the top)."),
    size: Optional[str] = SizeOption,
    spp: Optional[int] = SppOption,
    specular: Optional[Specular] = SpecularOption,
    convention: Optional[Convention] = ConventionOption,
    shading: Optional[Shading] = ShadingOption,
    integrator: Optional[Integrator] = IntegratorOption,
    seed: Optional[int] = typer.Option(None, help="Random seed (whitted, path, ao)."),
    max_depth: Optional[int] = typer.Option(None, help="Maximum path depth (whitted, path)."),
    max_memory: Optional[str] = MaxMemoryOption,
    quiet: bool = QuietOption,
    strict: bool = StrictOption,
):
    """Explain one pixel with the scene's own integrator: the local model's equation term by term; Whitted's
    shadow tests and reflected and refracted parts; the path tracer's term buffers with their standard errors."""
    from . import api
    from .explain import explain

    x, y = parse_pixel(pixel)
    width, height = parse_image_size(size)
    with memory_limit_from(max_memory), DelayedProgress(f"explaining {scene.name}"):
        loaded = api.apply_overrides(api.load_scene(scene), width=width, height=height, spp=spp,
                                     specular=value_of(specular), convention=value_of(convention),
                                     shading=value_of(shading), integrator=value_of(integrator), seed=seed,
                                     max_depth=max_depth)
        if not (0 <= x < loaded.camera.width and 0 <= y < loaded.camera.height):
            raise InputError(scene, "--pixel", f"({x}, {y}) lies outside the "
                             f"{loaded.camera.width}x{loaded.camera.height} image")
        explanation = explain(api.with_matched_blinn_exponents(loaded), x, y)
    typer.echo(explanation.text())


@app.command()
@guarded("converting {scene} to {output}")
def convert(
    scene: Path = typer.Argument(..., help="Scene file (TOML, or glTF)."),
    output: Path = typer.Option(..., "-o", "--output", help="glTF file to write: .glb or .gltf."),
    quiet: bool = QuietOption,
    strict: bool = StrictOption,
):
    """Write a scene as glTF 2.0 with its lights (KHR_lights_punctual), camera and materials."""
    from . import api
    from .io.files import check_output_file
    from .io.gltf_writer import write_gltf

    if output.suffix.lower() not in (".glb", ".gltf"):
        raise InputError(output, "-o", "the suffix must be .glb or .gltf")
    check_output_file(output, "-o", inputs=[scene])
    loaded = api.load_scene(scene)
    saved(lambda: write_gltf(loaded, output), output, "-o")
    say(f"wrote {output}")


@app.command()
@guarded("writing the scene schema")
def schema(
    output: Optional[Path] = typer.Option(None, "-o", "--output",
                                          help="Write the schema to this file instead of printing it."),
):
    """Print the JSON Schema of the scene format, for editors that complete and check scene files."""
    import json

    from .io.files import atomic_write, check_output_file
    from .scene.schema import scene_json_schema

    text = json.dumps(scene_json_schema(), indent=2, ensure_ascii=False) + "\n"
    if output is None:
        sys.stdout.write(text)
        return
    check_output_file(output, "-o")

    def write():
        with atomic_write(output) as temporary:
            temporary.write_text(text, encoding="utf-8")

    saved(write, output, "-o")
    say(f"wrote {output}")


def parse_numbers(text: str, option: str) -> list[float]:
    try:
        values = [float(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise InputError(None, option, f"must be comma-separated numbers, got {text!r}") from None
    if not values:
        raise InputError(None, option, "needs at least one number")
    return values


@app.command()
@guarded("plotting the lobes to {output}")
def lobe(
    output: Path = typer.Option(..., "-o", "--output", help="Polar lobe figure: .png or .svg."),
    shininess: str = typer.Option("1,5,20,100", help="Shininess values (columns), comma-separated."),
    incidence: str = typer.Option("0,30,60", help="Angles of incidence in degrees (rows), comma-separated."),
    match: Optional[LobeMatch] = choice("Blinn's exponent: rule (4n) or fit; by default the same n."),
    highlights: Optional[Path] = typer.Option(None, help="Also write the Phong/Blinn highlight shapes here."),
    match_figure: Optional[Path] = typer.Option(None, help="Also write the exponent-matching figure here."),
):
    """Plot the polar lobes of cos^n for Phong (around R) and Blinn (around N, through H)."""
    from .figures import lobes
    from .io.files import check_output_file

    for path, option in ((output, "-o"), (highlights, "--highlights"), (match_figure, "--match-figure")):
        if path is not None:
            check_output_file(path, option)
    match = value_of(match)
    shininess_values = parse_numbers(shininess, "--shininess")
    incidence_values = parse_numbers(incidence, "--incidence")
    written = [saved(lambda: lobes.plot_lobes(output, shininess_values, incidence_values, blinn_match=match),
                     output, "-o")]
    if highlights is not None:
        written.append(saved(lambda: lobes.highlight_shapes(highlights, shininess_values[len(shininess_values) // 2],
                                                            blinn_match=match or "rule"), highlights, "--highlights"))
    if match_figure is not None:
        written.append(saved(lambda: lobes.plot_exponent_match(match_figure, shininess_values),
                             match_figure, "--match-figure"))
    for path in written:
        say(f"wrote {path}")


@app.command()
@guarded("comparing {a} and {b}")
def compare(
    a: Path = typer.Argument(..., help="Scene file (TOML) or image (.png, .exr, .npy)."),
    b: Path = typer.Argument(..., help="Scene file or image to compare with A."),
    output: Path = typer.Option(..., "-o", "--output", help="Figure A | B | difference heat map: .png or .svg."),
    size: Optional[str] = SizeOption,
    spp: Optional[int] = SppOption,
    a_specular: Optional[Specular] = choice("Highlight model for A: blinn or phong."),
    b_specular: Optional[Specular] = choice("Highlight model for B: blinn or phong."),
    a_convention: Optional[Convention] = choice("Convention for A: lecture or opengl."),
    b_convention: Optional[Convention] = choice("Convention for B: lecture or opengl."),
    a_integrator: Optional[Integrator] = choice("Integrator for A: local, whitted, path or ao."),
    b_integrator: Optional[Integrator] = choice("Integrator for B: local, whitted, path or ao."),
    difference: Difference = typer.Option(Difference.rms, case_sensitive=False,
                                          help="Heat map of rms (over channels) or luminance differences."),
    srgb: bool = typer.Option(False, "--srgb", help="sRGB-decode PNG inputs (PNGs written with the srgb encoding)."),
    max_memory: Optional[str] = MaxMemoryOption,
    quiet: bool = QuietOption,
    strict: bool = StrictOption,
):
    """Compare two scenes or images: side by side, a difference heat map, RMSE and PSNR."""
    from .compare import compare_paths
    from .io.files import check_output_file

    check_output_file(output, "-o", inputs=[a, b])
    width, height = parse_image_size(size)
    with memory_limit_from(max_memory):
        result = saved(lambda: compare_paths(
            a, b, output, {"width": width, "height": height, "spp": spp},
            overrides_a={"specular": value_of(a_specular), "convention": value_of(a_convention),
                         "integrator": value_of(a_integrator)},
            overrides_b={"specular": value_of(b_specular), "convention": value_of(b_convention),
                         "integrator": value_of(b_integrator)},
            difference=difference.value, srgb=srgb), output, "-o")
    typer.echo(f"RMSE {result.rmse:.6g}  PSNR {result.psnr:.2f} dB  max |a-b| {result.max_abs:.6g}")
    say(f"wrote {result.out_path}")


@app.command()
@guarded("building the gallery in {outdir}")
def gallery(
    outdir: Path = typer.Argument(..., help="Folder for index.html and the images (created if missing)."),
    scale: float = typer.Option(1.0, help="Multiply every scene's resolution, e.g. 0.25 for a quick run."),
    spp: Optional[int] = typer.Option(None, help="Samples per pixel for every scene (default: each scene's)."),
    only: Optional[str] = typer.Option(None, help="Comma-separated entry ids to render (default: all)."),
    force: bool = typer.Option(False, "--force", help="Re-render even entries that are up to date."),
    max_memory: Optional[str] = MaxMemoryOption,
    quiet: bool = QuietOption,
    strict: bool = StrictOption,
):
    """Render the lecture's figures and write a self-contained OUTDIR/index.html; re-renders only what changed."""
    from ._numba_cache import watching_compiles
    from .gallery import build_gallery
    from .io.files import check_output_folder

    names = [name.strip() for name in only.split(",") if name.strip()] if only is not None else None
    check_output_folder(outdir, "OUTDIR")
    with memory_limit_from(max_memory), Progress(
            SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(), TimeElapsedColumn(),
            console=stderr, transient=True) as bar:
        task = bar.add_task("gallery", total=None, label="gallery")

        def progress(done, total, label):
            bar.update(task, completed=done, total=max(total, 1), description=label, label=label)

        def compiled(seconds):
            bar.update(task, description=bar.tasks[0].fields["label"])

        with watching_compiles(lambda: bar.update(task, description=COMPILING_NOTE), compiled):
            report = build_gallery(outdir, scale=scale, spp=spp, progress=progress, only=names, force=force)
    for entry_id, problem in report.failed.items():
        say(f"inei: {entry_id}: {problem}")
    say(f"wrote {report.index} ({len(report.rendered)} rendered, {len(report.skipped)} up to date, "
        f"{len(report.failed)} failed, {report.seconds:.1f} s)")
    if report.interrupted:
        say("inei: gallery: interrupted; run it again to finish")
        raise typer.Exit(EXIT_INTERRUPTED)
    if report.failed:
        raise typer.Exit(EXIT_BUG)


@app.command()
@guarded("running the job {job}")
def batch(
    job: Path = typer.Argument(..., help="Job file (TOML): sweeps, animations, relighting datasets."),
    output: Optional[Path] = typer.Option(None, "-o", "--output", help="Output folder (default: the job's)."),
    scheduler: Optional[str] = typer.Option(None, help="Run on a Dask cluster: tcp://HOST:PORT."),
    workers: Optional[int] = typer.Option(None, help="Local worker processes (default: one per core)."),
    manifest: Optional[str] = typer.Option(None, help="Manifest format: parquet or jsonl (default: the job's)."),
    contact_sheet: bool = typer.Option(False, "--contact-sheet", help="Also write the items as a labelled grid."),
    video: bool = typer.Option(False, "--video", help="Also write the animation's frames as an MP4."),
    yes: bool = typer.Option(False, "--yes", help="Render a job of more items than the usual bound."),
):
    """Render every item of a job file; a re-run skips the items already done."""
    from .batch.command import batch_command

    status = batch_command(job, output=output, workers=workers, scheduler=scheduler, yes=yes, manifest=manifest,
                           contact_sheet=contact_sheet, video=video, console=stderr)
    raise typer.Exit(status)


@app.command()
@guarded("serving {target}")
def serve(
    target: Optional[Path] = typer.Argument(None, metavar="[SCENE|FOLDER]",
                                            help="A scene file (opened first) or a folder; default: the examples."),
    host: str = typer.Option("127.0.0.1", help="Address to listen on; another than loopback needs --allow-remote."),
    port: int = typer.Option(8765, help="Port to listen on (0: any free port)."),
    allow_remote: bool = typer.Option(False, "--allow-remote",
                                      help="Listen on an address other machines can reach (prints a warning)."),
):
    """The lighting explorer in the browser: change every parameter of the equation and watch the render follow."""
    from .io.examples import EXAMPLES_DIR
    from .web.server import check_address, check_port, make_server, served

    what = served(target, EXAMPLES_DIR)
    warning = check_address(host, port, allow_remote)
    check_port(host, port)
    if warning:
        say(f"inei: warning: {warning.format(host=host, port=port, folder=what.folder)}")
    server = make_server(what, host, port)
    say(f"inei: serving {what.folder} at http://{host if ':' not in host else f'[{host}]'}:{port}/ (Ctrl-C stops)")
    try:
        server.run()
    except KeyboardInterrupt:
        pass
    interrupts.clear()
    say("inei: explorer stopped")


examples_app = typer.Typer(help="The example scenes shipped with inei: list them, or copy them out.",
                            invoke_without_command=True, no_args_is_help=False)
app.add_typer(examples_app, name="examples")


@examples_app.callback()
def examples(context: typer.Context):
    """List the example scenes (name and title); ``inei examples copy DIR`` copies them out."""
    from .io.examples import list_examples

    if context.invoked_subcommand is None:
        listed = list_examples()
        width = max(len(example.name) for example in listed)
        for example in listed:
            typer.echo(f"{example.name:<{width}}  {example.title}")


@examples_app.command("copy")
@guarded("copying the examples to {directory}")
def examples_copy(
    directory: Path = typer.Argument(..., metavar="DIR", help="Folder to copy into (created if missing)."),
    force: bool = typer.Option(False, "--force", help="Overwrite files of the same name."),
):
    """Copy every example scene and the assets they read into DIR; render them from there."""
    from .io.examples import copy_examples

    written = copy_examples(directory, overwrite=force)
    say(f"wrote {len(written)} files to {directory}")


def main():  # pragma: no cover - console entry point; inei.__main__ adds start-up and signal handling
    """Run the command line (``inei.__main__.main`` is the console entry that also guards start-up)."""
    app()
