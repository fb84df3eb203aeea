"""The ``inei`` command line: argument parsing and reporting only; the work is in :mod:`inei.api`."""
from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from .denoise import available as denoiser_available
from .errors import InputError

app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="inei (陰影): the classic illumination model, exactly, and a path tracer.")
stderr = Console(stderr=True)
PROGRESS_DELAY_SECONDS = 1.0
OUTPUT_SUFFIXES = (".png", ".exr", ".npy")


def fail(error: InputError) -> None:
    """Report bad input on one line and exit with status 2."""
    stderr.print(f"inei: {error.line()}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(2)


class DelayedProgress:
    """A progress bar that appears only once a render has taken longer than about a second."""

    def __init__(self, description: str, pixels: int = 0, delay: float = PROGRESS_DELAY_SECONDS):
        """``pixels`` > 0 shows a samples-per-second rate (progress counted in samples per pixel)."""
        self.description, self.pixels, self.delay = description, pixels, delay
        self.done, self.total = 0, None
        self.started = time.perf_counter()
        self._lock = threading.Lock()
        self._progress = None
        self._task = None
        self._timer = threading.Timer(delay, self._show)
        self._timer.daemon = True

    def __enter__(self):
        self._timer.start()
        return self

    def _show(self):
        with self._lock:
            if self._progress is not None:
                return
            self._progress = Progress(TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(),
                                      TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("ETA"),
                                      TimeRemainingColumn(), console=stderr, transient=True)
            self._progress.start()
            self._task = self._progress.add_task(self.description, total=self.total, completed=self.done, rate="")

    def __call__(self, done, total=None):
        with self._lock:
            self.done, self.total = done, total
            if self._progress is not None:
                elapsed = max(time.perf_counter() - self.started, 1e-9)
                rate = f"{done * self.pixels / elapsed / 1e6:.2f} M samples/s" if done and self.pixels else ""
                self._progress.update(self._task, completed=done, total=total, rate=rate)

    def __exit__(self, *exc):
        self._timer.cancel()
        with self._lock:
            if self._progress is not None:
                self._progress.stop()
            self._progress = True  # never show after the end


def parse_size(size: Optional[str]) -> tuple[Optional[int], Optional[int]]:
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


SpecularOption = typer.Option(None, help="Highlight model for every material: blinn or phong.")
ConventionOption = typer.Option(None, help="lecture (the lecture's equation) or opengl (OpenGL 2.1 fixed-function).")
ShadingOption = typer.Option(None, help="phong (per pixel), gouraud (per vertex) or flat (per face).")
SizeOption = typer.Option(None, help="Image size WIDTHxHEIGHT, e.g. 640x480.")
SppOption = typer.Option(None, help="Samples per pixel (antialiasing; path tracer samples).")
BlinnMatchOption = typer.Option(None, help="Blinn-Phong's exponent: none (as written), rule (4 K_shi) or fit.")


@app.command()
def render(
    scene: Path = typer.Argument(..., help="Scene file (TOML)."),
    output: Path = typer.Option(..., "-o", "--output", help="Output image: .png, .exr (float, with AOVs) or .npy."),
    size: Optional[str] = SizeOption,
    spp: Optional[int] = SppOption,
    specular: Optional[str] = SpecularOption,
    convention: Optional[str] = ConventionOption,
    shading: Optional[str] = ShadingOption,
    integrator: Optional[str] = typer.Option(None, help="local, whitted, path or ao."),
    time_budget: Optional[float] = typer.Option(None, "--time", help="Seconds a progressive render may take."),
    seed: Optional[int] = typer.Option(None, help="Random seed of the path tracer."),
    max_depth: Optional[int] = typer.Option(None, help="Maximum path depth (whitted, path)."),
    encoding: Optional[str] = typer.Option(None, help="PNG encoding: clamp (OpenGL-like, no gamma) or srgb."),
    aov_dir: Optional[Path] = typer.Option(None, help="Also write every term buffer as DIR/NAME.exr."),
    blinn_match: Optional[str] = BlinnMatchOption,
    denoise: bool = typer.Option(False, "--denoise", help="A denoised preview (Open Image Denoise); the image as "
                                 "rendered is kept as the EXR's raw layer or NAME.raw.png."),
):
    """Render a scene file to an image."""
    from . import api

    try:
        if output.suffix.lower() not in OUTPUT_SUFFIXES:
            raise InputError(output, "-o", f"the suffix must be one of {', '.join(OUTPUT_SUFFIXES)}")
        if not output.parent.exists():
            raise InputError(output, "-o", "the folder does not exist")
        if time_budget is not None and time_budget <= 0:
            raise InputError(None, "--time", f"must be > 0, got {time_budget}")
        if denoise and not denoiser_available():
            raise InputError(None, "--denoise", "needs Open Image Denoise: pip install pyoidn")
        width, height = parse_size(size)
        loaded = api.load_scene(scene)
        loaded = api.apply_overrides(loaded, width=width, height=height, spp=spp, specular=specular,
                                     convention=convention, shading=shading, integrator=integrator, seed=seed,
                                     max_depth=max_depth, encoding=encoding, blinn_match=blinn_match)
        pixels = loaded.camera.width * loaded.camera.height if loaded.settings.integrator != "local" else 0
        with DelayedProgress(f"rendering {scene.name}", pixels) as progress:
            result = api.render(loaded, aovs=aov_dir is not None or output.suffix.lower() == ".exr",
                                time_budget=time_budget, progress=progress, denoise=denoise)
    except InputError as error:
        fail(error)
    result.save(output)
    if aov_dir is not None:
        result.save_aovs(aov_dir)
    note = " (interrupted)" if result.interrupted else ""
    stderr.print(f"wrote {output} ({result.image.shape[1]}x{result.image.shape[0]}, {result.spp} spp, "
                 f"{result.seconds:.2f} s){note}", markup=False, highlight=False)


@app.command()
def explain(
    scene: Path = typer.Argument(..., help="Scene file (TOML)."),
    pixel: str = typer.Option(..., help="Pixel X,Y (column, row from the top)."),
    size: Optional[str] = SizeOption,
    spp: Optional[int] = SppOption,
    specular: Optional[str] = SpecularOption,
    convention: Optional[str] = ConventionOption,
    shading: Optional[str] = ShadingOption,
):
    """Print the lecture's equation with one pixel's numbers substituted, term by term."""
    from . import api
    from .explain import explain_pixel

    try:
        x, y = parse_pixel(pixel)
        width, height = parse_size(size)
        loaded = api.apply_overrides(api.load_scene(scene), width=width, height=height, spp=spp,
                                     specular=specular, convention=convention, shading=shading)
        if loaded.settings.integrator != "local":
            loaded = loaded.with_settings(integrator="local")
        if not (0 <= x < loaded.camera.width and 0 <= y < loaded.camera.height):
            raise InputError(scene, "--pixel", f"({x}, {y}) lies outside the "
                             f"{loaded.camera.width}x{loaded.camera.height} image")
        explanation = explain_pixel(api.with_matched_blinn_exponents(loaded), x, y)
    except InputError as error:
        fail(error)
    typer.echo(explanation.text())


def parse_numbers(text: str, option: str) -> list[float]:
    try:
        values = [float(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise InputError(None, option, f"must be comma-separated numbers, got {text!r}") from None
    if not values:
        raise InputError(None, option, "needs at least one number")
    return values


def check_output_folder(path: Optional[Path], option: str = "-o") -> None:
    if path is not None and not path.parent.exists():
        raise InputError(path, option, "the folder does not exist")


@app.command()
def lobe(
    output: Path = typer.Option(..., "-o", "--output", help="Polar lobe figure: .png or .svg."),
    shininess: str = typer.Option("1,5,20,100", help="Shininess values (columns), comma-separated."),
    incidence: str = typer.Option("0,30,60", help="Angles of incidence in degrees (rows), comma-separated."),
    match: Optional[str] = typer.Option(None, help="Blinn's exponent: rule (4n) or fit; by default the same n."),
    highlights: Optional[Path] = typer.Option(None, help="Also write the Phong/Blinn highlight shapes here."),
    match_figure: Optional[Path] = typer.Option(None, help="Also write the exponent-matching figure here."),
):
    """Plot the polar lobes of cos^n for Phong (around R) and Blinn (around N, through H)."""
    from .figures import lobes

    try:
        for path, option in ((output, "-o"), (highlights, "--highlights"), (match_figure, "--match-figure")):
            check_output_folder(path, option)
        if match is not None and match not in ("rule", "fit"):
            raise InputError(None, "--match", f"must be rule or fit, got {match!r}")
        shininess_values = parse_numbers(shininess, "--shininess")
        incidence_values = parse_numbers(incidence, "--incidence")
        written = [lobes.plot_lobes(output, shininess_values, incidence_values, blinn_match=match)]
        if highlights is not None:
            written.append(lobes.highlight_shapes(highlights, shininess_values[len(shininess_values) // 2],
                                                  blinn_match=match or "rule"))
        if match_figure is not None:
            written.append(lobes.plot_exponent_match(match_figure, shininess_values))
    except InputError as error:
        fail(error)
    for path in written:
        stderr.print(f"wrote {path}", markup=False, highlight=False)


@app.command()
def compare(
    a: Path = typer.Argument(..., help="Scene file (TOML) or image (.png, .exr, .npy)."),
    b: Path = typer.Argument(..., help="Scene file or image to compare with A."),
    output: Path = typer.Option(..., "-o", "--output", help="Figure A | B | difference heat map: .png or .svg."),
    size: Optional[str] = SizeOption,
    spp: Optional[int] = SppOption,
    a_specular: Optional[str] = typer.Option(None, help="Highlight model for A: blinn or phong."),
    b_specular: Optional[str] = typer.Option(None, help="Highlight model for B: blinn or phong."),
    a_convention: Optional[str] = typer.Option(None, help="Convention for A: lecture or opengl."),
    b_convention: Optional[str] = typer.Option(None, help="Convention for B: lecture or opengl."),
    a_integrator: Optional[str] = typer.Option(None, help="Integrator for A: local, whitted, path or ao."),
    b_integrator: Optional[str] = typer.Option(None, help="Integrator for B: local, whitted, path or ao."),
    difference: str = typer.Option("rms", help="Heat map of rms (over channels) or luminance differences."),
    srgb: bool = typer.Option(False, "--srgb", help="sRGB-decode PNG inputs (PNGs written with the srgb encoding)."),
):
    """Compare two scenes or images: side by side, a difference heat map, RMSE and PSNR."""
    from .compare import compare_paths

    try:
        check_output_folder(output)
        width, height = parse_size(size)
        result = compare_paths(
            a, b, output, {"width": width, "height": height, "spp": spp},
            overrides_a={"specular": a_specular, "convention": a_convention, "integrator": a_integrator},
            overrides_b={"specular": b_specular, "convention": b_convention, "integrator": b_integrator},
            difference=difference, srgb=srgb)
    except InputError as error:
        fail(error)
    typer.echo(f"RMSE {result.rmse:.6g}  PSNR {result.psnr:.2f} dB  max |a-b| {result.max_abs:.6g}")
    stderr.print(f"wrote {result.out_path}", markup=False, highlight=False)


@app.command()
def gallery(
    outdir: Path = typer.Argument(..., help="Folder for index.html and the images (created if missing)."),
    scale: float = typer.Option(1.0, help="Multiply every scene's resolution, e.g. 0.25 for a quick run."),
    spp: Optional[int] = typer.Option(None, help="Samples per pixel for every scene (default: each scene's)."),
    only: Optional[str] = typer.Option(None, help="Comma-separated entry ids to render (default: all)."),
    force: bool = typer.Option(False, "--force", help="Re-render even entries that are up to date."),
):
    """Render the lecture's figures and write a self-contained OUTDIR/index.html; re-renders only what changed."""
    from .gallery import build_gallery

    try:
        names = [name.strip() for name in only.split(",") if name.strip()] if only is not None else None
        with Progress(TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(), TimeElapsedColumn(),
                      console=stderr, transient=True) as bar:
            task = bar.add_task("gallery", total=None)

            def progress(done, total, label):
                bar.update(task, completed=done, total=max(total, 1), description=label)

            report = build_gallery(outdir, scale=scale, spp=spp, progress=progress, only=names, force=force)
    except InputError as error:
        fail(error)
    for entry_id, problem in report.failed.items():
        stderr.print(f"inei: {entry_id}: {problem}", markup=False, highlight=False, soft_wrap=True)
    stderr.print(f"wrote {report.index} ({len(report.rendered)} rendered, {len(report.skipped)} up to date, "
                 f"{len(report.failed)} failed, {report.seconds:.1f} s)", markup=False, highlight=False, soft_wrap=True)
    if report.interrupted:
        stderr.print("inei: gallery: interrupted; run it again to finish", markup=False, highlight=False)
        raise typer.Exit(130)
    if report.failed:
        raise typer.Exit(1)


def main():  # pragma: no cover - console entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
