"""Golden images of the local model: small float renders of the examples, stored as EXR.

Regenerate after an intended change with ``python -m tests.integrators.golden`` and say why
in the commit message.
"""
from tests.paths import EXAMPLES, ROOT

GOLDEN_DIR = ROOT / "tests" / "data" / "golden"
# name: (example file, render overrides)
GOLDEN = {
    "phong_vs_blinn": ("phong_vs_blinn.toml", dict(width=64, height=32, spp=4)),
    "teapot_gouraud": ("teapot.toml", dict(width=64, height=48, spp=1, shading="gouraud")),
    "coloured_lights_opengl_flat": ("coloured_lights.toml", dict(width=64, height=48, spp=1, convention="opengl",
                                                                 shading="flat")),
    "spot_exponent_series": ("spot_exponent_series.toml", dict(width=80, height=20, spp=4)),
    "attenuation_physical": ("attenuation_physical.toml", dict(width=48, height=36, spp=1, specular="phong")),
}


def render_golden(name):
    import inei

    example, overrides = GOLDEN[name]
    return inei.render(EXAMPLES / example, **overrides).image


def main():
    from inei.io.images import write_exr

    GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
    for name in GOLDEN:
        write_exr(GOLDEN_DIR / f"{name}.exr", render_golden(name))
        print(f"wrote {GOLDEN_DIR / name}.exr")


if __name__ == "__main__":
    main()
