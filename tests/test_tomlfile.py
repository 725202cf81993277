"""Tests of the shared TOML reader: every failure names the file and what it should be."""

import pytest

from ecuboost.errors import ScenarioError
from ecuboost.tomlfile import read_toml


def test_reads_a_document(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('duration = 2.0\n[[segment]]\nt = 0.0\n')
    assert read_toml(path, ScenarioError, "scenario file") == {"duration": 2.0, "segment": [{"t": 0.0}]}


@pytest.mark.parametrize(
    "content, fragment",
    [(None, "no such scenario file"), ("dir", "is a directory"), (b"duration = = 2\n", "not valid TOML"),
     (b"\xff\xfe\x00bad", "not a UTF-8 TOML")],
)
def test_failures_name_the_file(tmp_path, content, fragment):
    path = tmp_path / "s.toml"
    if content == "dir":
        path.mkdir()
    elif content is not None:
        path.write_bytes(content)
    with pytest.raises(ScenarioError, match=fragment) as info:
        read_toml(path, ScenarioError, "scenario file")
    assert str(path) in str(info.value)
