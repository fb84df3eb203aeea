"""MTL libraries: the one-to-one colour mapping, illum, dissolve, textures and errors."""
import warnings

import pytest

from inei.errors import InputError
from inei.io.mtl import GLASS_IOR, parse_mtl, read_mtl
from tests.paths import ASSETS

TINYOBJ = ASSETS / "tinyobjloader" / "models"
ASSIMP = ASSETS / "assimp" / "test" / "models" / "OBJ"
MCGUIRE = ASSETS / "cornellbox-mcguire"

needs_assets = pytest.mark.skipif(not ASSETS.exists(), reason="shared assets not present")


def one(text: str):
    (record,) = parse_mtl(text, "inline.mtl").values()
    return record


def expect_error(text: str, field: str, *words):
    with pytest.raises(InputError) as info:
        parse_mtl(text, "bad.mtl")
    assert info.value.file == "bad.mtl" and info.value.field == field
    message = str(info.value)
    assert message.startswith(f"bad.mtl: {field}: ")
    for word in words:
        assert word in message, message


# ------------------------------------------------------------------ one-to-one mapping

def test_colours_map_one_to_one():
    record = one("newmtl m\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nNs 42\nKe 1 2 3\nNi 1.33\n")
    material = record.material
    assert material.ambient == (0.1, 0.2, 0.3)
    assert material.diffuse == (0.4, 0.5, 0.6)
    assert material.specular == (0.7, 0.8, 0.9)
    assert material.shininess == 42.0
    assert material.emission == (1.0, 2.0, 3.0)
    assert material.ior == 1.33
    assert material.specular_model is None  # no illum: the render chooses
    assert record.illum is None and record.dissolve == 1.0


def test_single_value_colour_is_grey_and_absent_values_keep_defaults():
    material = one("newmtl m\nKd 0.25\n").material
    assert material.diffuse == (0.25, 0.25, 0.25)
    assert material.ambient == (0.2, 0.2, 0.2) and material.specular == (0.0, 0.0, 0.0)


def test_keywords_are_case_insensitive_and_comments_trail():
    material = one("newmtl m\n  kd 0.63 0.065 0.05 # Red\n\tKS 1 1 1\n").material
    assert material.diffuse == (0.63, 0.065, 0.05) and material.specular == (1.0, 1.0, 1.0)


def test_ni_zero_means_unset():
    assert one("newmtl m\nNi 0\n").material.ior == 1.0


# ------------------------------------------------------------------ illum

BASE = "newmtl m\nKa 0.1 0.1 0.1\nKd 0.5 0.4 0.3\nKs 0.9 0.8 0.7\nNs 20\n"


def test_illum_0_is_colour_only():
    material = one(BASE + "illum 0\n").material
    assert material.emission == (0.5, 0.4, 0.3)
    assert material.diffuse == material.ambient == material.specular == (0.0, 0.0, 0.0)


def test_illum_1_has_no_highlight():
    material = one(BASE + "illum 1\n").material
    assert material.specular == (0.0, 0.0, 0.0) and material.diffuse == (0.5, 0.4, 0.3)


@pytest.mark.parametrize("illum", [2, 10])
def test_illum_2_is_blinn_phong(illum):
    material = one(BASE + f"illum {illum}\n").material
    assert material.specular == (0.9, 0.8, 0.7) and material.specular_model == "blinn"
    assert material.mirror == (0.0, 0.0, 0.0) and material.transmission == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("illum", [3, 5, 8])
def test_reflective_illum_is_a_mirror_of_ks(illum):
    material = one(BASE + f"illum {illum}\n").material
    assert material.mirror == (0.9, 0.8, 0.7) and material.transmission == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("illum", [4, 6, 7, 9])
def test_transparent_illum_is_glass(illum):
    assert one(BASE + f"illum {illum}\nTf 0.9 1 0.8\nNi 1.45\n").material.transmission == (0.9, 1.0, 0.8)
    assert one(BASE + f"illum {illum}\nNi 1.45\n").material.ior == 1.45
    assert one(BASE + f"illum {illum}\nd 0.25\n").material.transmission == (0.75, 0.75, 0.75)
    glass = one(BASE + f"illum {illum}\nd 1\n").material
    assert glass.transmission == (1.0, 1.0, 1.0) and glass.ior == GLASS_IOR
    assert one(BASE + f"illum {illum}\nKt 0.1 0.2 0.3\n").material.transmission == (0.1, 0.2, 0.3)


def test_illum_beyond_the_specification_warns():
    with pytest.warns(UserWarning, match="illum 11"):
        assert one(BASE + "illum 11\n").illum == 2


# ------------------------------------------------------------------ dissolve

@needs_assets
def test_d_wins_over_tr_in_either_order_issue_43():
    records = read_mtl(TINYOBJ / "tr-and-d-issue-43.mtl")
    assert [r.dissolve for r in records.values()] == [0.75, 0.75]


def test_tr_alone_is_one_minus_d():
    assert one("newmtl m\nTr 0.3\n").dissolve == pytest.approx(0.7)


@needs_assets
@pytest.mark.parametrize("name, keyword", [("issue-95.mtl", "Kt"), ("issue-95-2.mtl", "Tf")])
def test_transmittance_filter_issue_95(name, keyword):
    record = read_mtl(TINYOBJ / name)["default"]
    assert record.values[keyword] == (0.1, 0.2, 0.3)


# ------------------------------------------------------------------ names

def test_names_with_spaces_empty_and_indented():
    records = parse_mtl("newmtl Hard Shiny  Plastic \n Kd 1 0 0\n\t newmtl   aaa\nnewmtl \nKd 0.5 0.5 0.5\n", "x.mtl")
    assert list(records) == ["Hard Shiny Plastic", "aaa", ""]
    assert records[""].material.diffuse == (0.5, 0.5, 0.5)
    assert records["Hard Shiny Plastic"].material.name == "Hard Shiny Plastic"
    assert records["aaa"].line == 3


def test_duplicate_names_warn_and_the_later_wins():
    with pytest.warns(UserWarning, match="defined again"):
        records = parse_mtl("newmtl a\nKd 1 0 0\nnewmtl a\nKd 0 1 0\n", "x.mtl")
    assert records["a"].material.diffuse == (0.0, 1.0, 0.0)


@needs_assets
def test_leading_spaces_in_newmtl_issue_356():
    assert list(read_mtl(TINYOBJ / "issue-356-leading-spaces-newmtl.mtl")) == ["aaa"]


@needs_assets
def test_max2mtl_names_with_commas():
    records = read_mtl(ASSIMP / "box_spaces.mtl")
    assert "Material name with many, many spaces" in records and len(records) == 12


# ------------------------------------------------------------------ textures

@needs_assets
def test_texture_options_issue_85():
    records = read_mtl(TINYOBJ / "texture-options-issue-85.mtl")
    assert list(records) == ["default", "bm2", "bm3"]
    default = records["default"].textures
    assert default["map_ka"].options == {"-clamp": ("on",)} and default["map_ka"].filename == "ambient.jpg"
    assert default["map_kd"].options == {"-o": ("0.1",)} and default["map_kd"].filename == "diffuse.jpg"
    assert default["map_ks"].options == {"-s": ("0.1", "0.2")}
    assert default["map_ns"].options == {"-t": ("0.1", "0.2", "0.3")}
    assert default["map_bump"].options == {"-bm": ("3",)}
    bm2 = records["bm2"].textures
    assert bm2["map_ns"].options == {"-mm": ("0.1", "0.3")}
    assert bm2["map_bump"].filename == "bumpmap2.jpg"  # -bm after the file name
    assert bm2["map_bump"].options == {"-imfchan": ("r",), "-bm": ("1.5",)}
    bm3 = records["bm3"].textures
    assert bm3["map_kd"].options == {"-type": ("sphere",)} and bm3["disp"].options == {"-type": ("cube_back",)}
    assert bm3["map_d"].filename == "alpha.jpg"


@needs_assets
def test_texture_names_with_blanks():
    records = read_mtl(TINYOBJ / "texture-filename-with-whitespace.mtl")
    assert records["white"].textures["map_kd"].filename == "texture 01.png"
    bump = records["red"].textures["bump"]
    assert bump.filename == "bump 01.png" and bump.options == {"-bm": ("2",)}


@needs_assets
def test_colorspace_texres_bump_refl_and_trailing_space():
    colour = read_mtl(TINYOBJ / "colorspace-issue-184.mtl")["default"].textures
    assert colour["map_kd"].options == {"-colorspace": ("sRGB",), "-o": ("0.1",)}
    assert "-colorspace" not in colour["map_ks"].options
    assert colour["map_bump"].options["-colorspace"] == ("linear",)
    texres = read_mtl(TINYOBJ / "issue-248-texres-texopt.mtl")["white"].textures["map_kd"]
    assert texres.options == {"-texres": ("512",)} and texres.filename == "input.jpg"
    assert read_mtl(TINYOBJ / "map-bump.mtl")["Material.001"].textures["map_bump"].filename == "bump.jpg"
    refl = read_mtl(TINYOBJ / "refl.mtl")
    assert len(refl) == 5 and refl["white"].textures["refl"].filename == "reflection.tga"
    assert read_mtl(TINYOBJ / "norm-texopt.mtl")["default"].textures["norm"].options == {"-bm": ("3",)}
    assert read_mtl(TINYOBJ / "issue-92.mtl")["default"].textures["map_kd"].filename == "tmp.png"


@needs_assets
def test_pbr_extension_is_recorded():
    record = read_mtl(TINYOBJ / "pbr-mat-ext.mtl")["pbr"]
    assert record.material.emission == (0.1, 0.1, 0.1)
    for keyword, value in {"Pr": 0.2, "Pm": 0.3, "Ps": 0.4, "Pc": 0.5, "Pcr": 0.6, "aniso": 0.7, "anisor": 0.8}.items():
        assert record.values[keyword] == (value,)
    names = {key: texture.filename for key, texture in record.textures.items()}
    assert names == {"map_pr": "roughness.tex", "map_pm": "metallic.tex", "map_ps": "sheen.tex",
                     "map_ke": "emissive.tex", "norm": "normalmap.tex"}


@needs_assets
def test_windows_texture_paths_resolve():
    records = read_mtl(ASSIMP / "spider.mtl")
    texture = records["Skin"].textures["map_kd"]
    assert texture.filename == ".\\wal67ar_small.jpg" and texture.path.exists()


def test_texture_without_a_file_warns():
    with pytest.warns(UserWarning, match="names no file"):
        assert one("newmtl m\nmap_Kd -bm 2\n").textures == {}


# ------------------------------------------------------------------ Cornell boxes

@needs_assets
def test_mcguire_cornell_box_materials():
    records = read_mtl(MCGUIRE / "akuna" / "CornellBox-Original.mtl")
    assert len(records) == 8
    assert records["light"].material.emission == (17.0, 12.0, 4.0)
    assert records["rightWall"].material.diffuse == (0.14, 0.45, 0.091)
    assert records["floor"].material.diffuse == (0.725, 0.71, 0.68)
    assert all(r.illum == 2 for r in records.values())


@needs_assets
def test_mcguire_glossy_materials():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        records = read_mtl(MCGUIRE / "pathed" / "scenes" / "cornell-glossy" / "CornellBox-Glossy.mtl")
    sphere = records["sphere"]
    assert sphere.dissolve == 1.0 and sphere.values["Tf"] == (1.0, 1.0, 1.0)
    assert sphere.material.transmission == (0.0, 0.0, 0.0)  # illum 2: Tf recorded, not glass


# ------------------------------------------------------------------ errors

@pytest.mark.parametrize("statement, keyword", [("Kd -0.1 0.2 0.3", "Kd"), ("Ka 0 -1 0", "Ka"), ("Ks -1", "Ks"),
                                                ("Ke 0 0 -2", "Ke"), ("Ns -5", "Ns"), ("Ni -1.5", "Ni"),
                                                ("d -0.5", "d"), ("Tr -0.1", "Tr"), ("Tf -0.1 0 0", "Tf"),
                                                ("illum -1", "illum")])
def test_negative_values_fail(statement, keyword):
    expect_error(f"# header\nnewmtl m\n{statement}\n", "line 3", keyword, "negative")


@pytest.mark.parametrize("statement, words", [("d 1.5", ("d", "[0, 1]")), ("Kd 0.1 0.2", ("Kd", "1 or 3")),
                                              ("Ns", ("Ns", "one number")), ("illum 2.5", ("illum", "whole")),
                                              ("Kd 0.1 abc 0.3", ("'abc'", "not a number")),
                                              ("Ns nan", ("'nan'", "finite")),
                                              ("map_Kd -bm", ("-bm", "argument"))])
def test_malformed_values_fail(statement, words):
    expect_error(f"newmtl m\n{statement}\n", "line 2", *words)


def test_missing_library_file(tmp_path):
    with pytest.raises(InputError) as info:
        read_mtl(tmp_path / "absent.mtl")
    assert str(tmp_path / "absent.mtl") in str(info.value) and "file not found" in str(info.value)


def test_statements_before_newmtl_warn():
    with pytest.warns(UserWarning, match="before any newmtl"):
        assert parse_mtl("Kd 1 1 1\nnewmtl a\n", "x.mtl")["a"].material.diffuse == (0.8, 0.8, 0.8)


def test_statements_before_newmtl_are_counted_not_quoted():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        records = parse_mtl("secret-word 1 2 3\nnewmtl a\nKd 1 0 0\n", "lib.mtl")
    assert list(records) == ["a"]
    (message,) = [str(w.message) for w in caught]
    assert message == "lib.mtl: line 1: 1 statement(s) before any newmtl; ignored"


def test_long_tokens_are_cut_in_messages():
    with pytest.raises(InputError) as info:
        parse_mtl("newmtl a\nillum " + "7" * 5000 + "x\n", "lib.mtl")
    assert len(str(info.value)) < 200
    with pytest.raises(InputError) as info:
        parse_mtl("newmtl " + "n" * 500 + "\nKd -1 0 0\n", "lib.mtl")
    assert "n" * 41 not in str(info.value)


# --- statements read but not used --------------------------------------------------------

def _unused_warnings(text):
    import warnings

    from inei.io.mtl import UnusedMtlWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parse_mtl(text, "lib.mtl")
    return [str(w.message) for w in caught if issubclass(w.category, UnusedMtlWarning)]


def test_keys_parsed_but_not_used_are_one_warning_per_file():
    text = "newmtl a\nKd 1 0 0\nPr 0.5\nmap_Kd tex.png\nrefl r.png\nnewmtl b\nPm 1\nd 0.5\nvendor_thing 3\n"
    assert _unused_warnings(text) == ["lib.mtl: Pm, Pr, d, refl, 1 other statement(s): parsed but not used "
                                      "by the renderers (ignored)"]


def test_texture_maps_the_renderers_read_are_not_named_unused():
    used = "".join(f"{keyword} t.png\n" for keyword in ("map_Ka", "map_Kd", "map_Ks", "map_Ke", "map_Ns", "map_d",
                                                         "norm", "bump", "map_bump"))
    assert _unused_warnings("newmtl a\n" + used) == []
    assert _unused_warnings("newmtl a\n" + used + "disp d.png\n") == [
        "lib.mtl: disp: parsed but not used by the renderers (ignored)"]


def test_used_keys_give_no_warning():
    assert _unused_warnings("newmtl a\nKa 0.1 0.1 0.1\nKd 1 0 0\nKs 0.5 0.5 0.5\nNs 20\nKe 0 0 0\nillum 2\n") == []
    assert _unused_warnings("newmtl glass\nillum 7\nTf 0.9 0.9 0.9\nNi 1.5\nd 0.2\n") == []  # a glass reads Tf and d
    assert _unused_warnings("newmtl opaque\nillum 2\nd 1\nTr 0\nTf 1 1 1\n") == []  # what exporters write
