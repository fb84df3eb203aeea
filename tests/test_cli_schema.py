"""``inei schema``: the scene format's JSON Schema on stdout or in a file."""
import json

from typer.testing import CliRunner

from inei.cli import app
from inei.scene.schema import scene_json_schema


def test_schema_prints_the_json_schema():
    result = CliRunner().invoke(app, ["schema"])
    assert result.exit_code == 0
    assert json.loads(result.stdout) == json.loads(json.dumps(scene_json_schema()))


def test_schema_writes_a_file_in_a_new_folder(tmp_path):
    output = tmp_path / "new" / "scene.schema.json"
    result = CliRunner().invoke(app, ["schema", "-o", str(output)])
    assert result.exit_code == 0, result.output
    assert json.loads(output.read_text(encoding="utf-8"))["title"] == "inei scene file"
