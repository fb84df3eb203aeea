"""The blinn_match render setting: Blinn-Phong's K_shi matched to Phong's where the model resolves to Blinn."""
import numpy as np
import pytest

from inei import api
from inei.errors import InputError
from inei.shading.lobes import blinn_exponent_for_phong
from inei.materials import Material
from inei.shading.matching import match_material, matched_shininess

from tests.paths import EXAMPLES

HIGHLIGHT_LEVEL = 0.5  # every channel above this: a highlight pixel (the spheres are blue)


def shininess_by_name(scene):
    """K_shi of every material the objects carry, by material name."""
    return {m.name: m.shininess for o in scene.objects for m in o.mesh.materials}


def test_the_file_setting_is_read_and_the_scene_keeps_the_files_shininess():
    scene = api.load_scene(EXAMPLES / "blinn_matched.toml")
    assert scene.settings.blinn_match == "rule"
    assert shininess_by_name(scene) == {"phong": 30.0, "blinn": 30.0}


def test_rule_multiplies_only_blinn_materials_by_four():
    matched = api.with_matched_blinn_exponents(api.load_scene(EXAMPLES / "blinn_matched.toml"))
    assert shininess_by_name(matched) == {"phong": 30.0, "blinn": 120.0}
    assert matched.materials["blinn"].shininess == 120.0
    assert matched.materials["phong"].shininess == 30.0


def test_fit_uses_the_lobe_fit():
    scene = api.apply_overrides(api.load_scene(EXAMPLES / "phong_vs_blinn.toml"), blinn_match="fit")
    matched = shininess_by_name(api.with_matched_blinn_exponents(scene))
    assert matched["phong"] == 30.0
    assert matched["blinn"] == pytest.approx(blinn_exponent_for_phong(30.0, "fit"))
    assert 4 * 30 < matched["blinn"] < 4 * 30 + 3


def test_none_leaves_the_scene_alone():
    scene = api.load_scene(EXAMPLES / "phong_vs_blinn.toml")
    assert api.with_matched_blinn_exponents(scene) is scene
    scene = api.apply_overrides(api.load_scene(EXAMPLES / "blinn_matched.toml"), blinn_match="none")
    assert shininess_by_name(api.with_matched_blinn_exponents(scene)) == {"phong": 30.0, "blinn": 30.0}


def test_the_specular_override_decides_which_materials_are_blinn():
    scene = api.load_scene(EXAMPLES / "blinn_matched.toml")
    as_phong = api.with_matched_blinn_exponents(api.apply_overrides(scene, specular="phong"))
    assert shininess_by_name(as_phong) == {"phong": 30.0, "blinn": 30.0}
    as_blinn = api.with_matched_blinn_exponents(api.apply_overrides(scene, specular="blinn"))
    assert shininess_by_name(as_blinn) == {"phong": 120.0, "blinn": 120.0}


def test_overrides_compose_in_any_order():
    scene = api.load_scene(EXAMPLES / "phong_vs_blinn.toml")
    one = api.apply_overrides(api.apply_overrides(scene, blinn_match="rule"), specular="phong")
    other = api.apply_overrides(api.apply_overrides(scene, specular="phong"), blinn_match="rule")
    assert shininess_by_name(api.with_matched_blinn_exponents(one)) == {"phong": 30.0, "blinn": 30.0}
    assert shininess_by_name(api.with_matched_blinn_exponents(other)) == {"phong": 30.0, "blinn": 30.0}


def test_objects_still_share_their_materials():
    scene = api.apply_overrides(api.load_scene(EXAMPLES / "shininess_series.toml"), blinn_match="rule")
    scene.objects.append(scene.objects[0])
    matched = api.with_matched_blinn_exponents(scene)
    assert matched.objects[0].mesh.materials[0] is matched.objects[-1].mesh.materials[0]


def test_unset_model_defaults_to_blinn_and_back_materials_follow_the_front():
    material = Material(shininess=10.0, back=Material(shininess=5.0, specular_model="phong"))
    matched = match_material(material, None, "rule")
    assert (matched.shininess, matched.back.shininess) == (40.0, 20.0)
    assert match_material(material.with_(specular_model="phong"), None, "rule").shininess == 10.0
    assert match_material(material, None, "none") is material


def test_zero_shininess_stays_zero():
    assert matched_shininess(0.0, "rule") == 0.0
    assert matched_shininess(0.0, "fit") == 0.0


def test_bad_values_are_input_errors():
    scene = api.load_scene(EXAMPLES / "phong_vs_blinn.toml")
    with pytest.raises(InputError, match="blinn_match"):
        api.apply_overrides(scene, blinn_match="quadruple")
    with pytest.raises(ValueError):
        matched_shininess(10.0, "quadruple")


def test_a_bad_file_value_is_an_input_error(tmp_path):
    text = (EXAMPLES / "blinn_matched.toml").read_text().replace('blinn_match = "rule"', 'blinn_match = "4n"')
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError, match="blinn_match"):
        api.load_scene(path)


def test_rendering_with_the_rule_shrinks_only_blinns_highlight():
    size = dict(width=160, height=80, spp=1)
    same = api.render(EXAMPLES / "phong_vs_blinn.toml", **size).image
    matched = api.render(EXAMPLES / "phong_vs_blinn.toml", blinn_match="rule", **size).image
    half = same.shape[1] // 2
    np.testing.assert_array_equal(matched[:, :half], same[:, :half])  # the Phong sphere
    highlight = lambda image: int((image[:, half:].min(axis=2) > HIGHLIGHT_LEVEL).sum())  # noqa: E731
    assert 0 < highlight(matched) < highlight(same)


def test_cli_blinn_match(tmp_path):
    from typer.testing import CliRunner

    from inei.cli import app

    scene = str(EXAMPLES / "phong_vs_blinn.toml")
    result = CliRunner().invoke(app, ["render", scene, "-o", str(tmp_path / "x.png"), "--blinn-match", "4n"])
    assert result.exit_code == 2 and "'--blinn-match': '4n' is not one of 'none', 'rule', 'fit'" in result.output
    result = CliRunner().invoke(app, ["render", scene, "-o", str(tmp_path / "x.png"), "--size", "64x32",
                                      "--blinn-match", "fit"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "x.png").is_file()
