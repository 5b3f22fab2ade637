"""The perception registry is the one list of backends: the task spec, the service, the CLI
and the docs all follow its table."""

from __future__ import annotations

import re

import pytest
from project import ROOT
from pydantic import ValidationError
from typer.testing import CliRunner

from crux.cli import app
from skills.perception.registry import ADAPTERS, BACKENDS, SERVED
from skills.perception.service_server import make_server
from skills.task_spec import PerceptionSpec, TaskSpec


def _adapter_error(name: object) -> str:
    with pytest.raises(ValidationError) as err:
        PerceptionSpec.model_validate({"adapter": name})
    (error,) = err.value.errors()
    assert error["loc"] == ("adapter",) and error["type"] == "literal_error"
    return error["msg"]


def test_a_task_spec_takes_the_in_process_backends_only() -> None:
    assert ADAPTERS == ("classical", "oracle", "service")
    assert [PerceptionSpec.model_validate({"adapter": a}).adapter for a in ADAPTERS[:2]] == [
        "classical",
        "oracle",
    ]
    listed = "Input should be 'classical', 'oracle' or 'service'"
    assert _adapter_error("magic") == listed  # the message pydantic's Literal gave
    assert _adapter_error(3) == listed  # not "a valid string"
    assert _adapter_error("orcale") == f"{listed} (did you mean 'oracle'?)"
    served_only = _adapter_error("sam3")
    assert "crux perception serve --backend sam3" in served_only and "'service'" in served_only
    schema = TaskSpec.model_json_schema()["$defs"]["PerceptionSpec"]["properties"]["adapter"]
    assert schema["enum"] == list(ADAPTERS) and schema["default"] == "classical"


def test_the_service_serves_the_served_backends_only() -> None:
    assert SERVED == ("classical", "sam3", "foundationpose")
    with pytest.raises(ValueError, match=r"'oracle' \(it runs in process only\)"):
        make_server("oracle", "127.0.0.1", 0)
    with pytest.raises(ValueError, match="unknown backend 'magic'; choose one of"):
        make_server("magic", "127.0.0.1", 0)


def test_the_cli_offers_the_served_backends_with_what_each_needs() -> None:
    cli = CliRunner()
    shown = cli.invoke(app, ["perception", "serve", "--help"], env={"COLUMNS": "400"})
    assert shown.exit_code == 0 and "|".join(SERVED) in shown.output
    for name in SERVED:
        assert BACKENDS[name].summary in shown.output and BACKENDS[name].needs in shown.output
    refused = cli.invoke(app, ["perception", "serve", "--backend", "oracle"])
    assert refused.exit_code == 2 and "is not one of classical, sam3" in refused.output


def test_the_docs_list_the_table() -> None:
    skills = (ROOT / "docs" / "skills.md").read_text()
    rows = re.findall(r"^\| `(\w+)` \|\s*(yes)?\s*\|\s*(yes)?\s*\|", skills, re.M)
    assert [name for name, _, _ in rows] == list(BACKENDS)
    assert tuple(name for name, here, _ in rows if here) == ADAPTERS
    assert tuple(name for name, _, served in rows if served) == SERVED
    for page in (skills, (ROOT / "README.md").read_text()):
        lists = re.findall(r"--backend ([\w\\|]+)", page)
        assert lists and {s.replace("\\", "") for s in lists} == {"|".join(SERVED)}
