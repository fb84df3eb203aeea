"""The scene format's JSON Schema (inei.scene.schema.scene_json_schema) agrees with the pydantic checks."""
import tomllib

import jsonschema
import pytest

from inei.scene.schema import scene_json_schema
from tests.paths import EXAMPLES


@pytest.fixture(scope="module")
def validator():
    schema = scene_json_schema()
    jsonschema.Draft7Validator.check_schema(schema)
    return jsonschema.Draft7Validator(schema)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_every_example_is_valid_under_the_schema(validator, path):
    assert list(validator.iter_errors(tomllib.loads(path.read_text(encoding="utf-8")))) == []


@pytest.mark.parametrize("scene", [
    {"camera": {"fov": 40, "zoom": 2}},                         # an unknown key
    {"lights": [{"type": "laser"}]},                            # an unknown light type
    {"objects": [{"primitive": "cone"}]},                       # an unknown primitive
    {"camera": {"resolution": [0, 32]}},                        # out of range
    {"render": {"spp": 1.5}},                                   # not an integer
    {"materials": {"red": {"diffuse": [1, 0]}}},                # a colour of two components
])
def test_what_the_file_refuses_the_schema_refuses(validator, scene):
    assert list(validator.iter_errors(scene))


def test_tuples_are_draft_7_item_arrays():
    position = scene_json_schema()["$defs"]["CameraSpec"]["properties"]["position"]
    assert len(position["items"]) == 3 and "prefixItems" not in position


def test_the_schema_documents_keys_and_defaults():
    camera = scene_json_schema()["$defs"]["CameraSpec"]["properties"]
    assert camera["fov"]["default"] == 40.0 and "degrees" in camera["fov"]["description"]
