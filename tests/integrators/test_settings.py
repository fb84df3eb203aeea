"""Each integrator reads its own render settings; a key it would ignore is reported on one line."""
import warnings

import pytest

import inei
from inei.integrators.settings import SETTINGS_USED, UnusedSettingWarning, unused_settings
from inei.scene.build import RenderSettings

SCENE = """
[camera]
resolution = [8, 6]

[render]
integrator = "{integrator}"
{extra}

[[lights]]
type = "point"
position = [0, 2, 4]

[[objects]]
primitive = "sphere"
"""


def write(tmp_path, integrator, extra=""):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.format(integrator=integrator, extra=extra))
    return path


def test_every_setting_is_read_by_some_integrator():
    read = set().union(*SETTINGS_USED.values()) | {"integrator"}
    assert read == set(RenderSettings.__dataclass_fields__)


@pytest.mark.parametrize("integrator, key, value", [
    ("path", "convention", '"opengl"'), ("path", "global_ambient", "0.2"), ("local", "max_depth", "3"),
    ("whitted", "shading", '"flat"'), ("ao", "specular", '"phong"'), ("local", "seed", "7"),
])
def test_a_key_the_integrator_ignores_is_one_warning_line(tmp_path, integrator, key, value):
    path = write(tmp_path, integrator, f"{key} = {value}")
    with pytest.warns(UnusedSettingWarning) as caught:
        inei.render(path, spp=1)
    messages = [str(w.message) for w in caught if issubclass(w.category, UnusedSettingWarning)]
    assert messages == [f"{path}: render.{key}: not used by the {integrator} integrator (ignored)"]


def test_keys_the_integrator_reads_stay_quiet(tmp_path):
    path = write(tmp_path, "path", "max_depth = 3\nseed = 2\nbackground = 0.1")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnusedSettingWarning)
        inei.render(path, spp=1)
        inei.render(write(tmp_path, "local", 'convention = "opengl"\ntwo_sided = true'))


def test_an_override_the_integrator_ignores_is_reported_too(tmp_path):
    with pytest.warns(UnusedSettingWarning, match="render.shading: not used by the path integrator"):
        inei.render(write(tmp_path, "path"), spp=1, shading="flat")


def test_unused_settings_names_only_the_ignored_keys():
    assert unused_settings("ao", ["spp", "ao_distance", "convention", "integrator"]) == ["convention"]
    assert unused_settings("local", SETTINGS_USED["local"]) == []
