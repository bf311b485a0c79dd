"""Contracts kept in one place (issue 10): result codes and the request's choice lists.

- ``planner.ResultCode`` copies the constants of PlanTrajectory.srv: parsed from the .srv here
  (so it runs without ROS, in ``make test-fast``), and compared with the generated module
  where it is importable.
- config.py is the one source of the choice lists (motions, profiles, optimizers, fitness
  sources, objectives, and whatever choice parameter is added later): the CLI's flags and help
  are generated from it; the srv comments and the README's request table are checked against
  it here, field by field, so a choice missing from either fails with its name.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from arm_traj_planner import config as cfg
from arm_traj_planner.cli import build_parser
from arm_traj_planner.planner import REQUEST_CHOICES, PlanRequest, ResultCode

ROOT = Path(__file__).resolve().parent.parent
SRV = ROOT / "msg_defs" / "srv" / "PlanTrajectory.srv"
README = ROOT / "README.md"

# A constant (int8 NAME=3) and a field with its comment (string motion  # 'joint', ...).
CONSTANT = re.compile(r"^\s*int\d+\s+([A-Z_][A-Z0-9_]*)\s*=\s*(-?\d+)\s*(#.*)?$")
FIELD = re.compile(r"^\s*([\w/]+(?:\[\])?)\s+([a-z_][a-z0-9_]*)\s*(?:#\s*(.*))?$")
QUOTED = re.compile(r"'([a-z0-9_]*)'")  # a quoted name (a choice, or '' = parameter)


def srv_sections() -> tuple[list[str], list[str]]:
    request, _, response = SRV.read_text(encoding="utf-8").partition("\n---\n")
    return request.splitlines(), response.splitlines()


def srv_constants() -> dict[str, int]:
    _, response = srv_sections()
    return {m.group(1): int(m.group(2)) for line in response if (m := CONSTANT.match(line))}


def srv_request_fields() -> dict[str, tuple[str, str]]:
    """Request field name -> (type, comment)."""
    request, _ = srv_sections()
    found = {}
    for line in request:
        if line.lstrip().startswith("#"):
            continue
        match = FIELD.match(line)
        if match:
            found[match.group(2)] = (match.group(1), match.group(3) or "")
    return found


# -- result codes ---------------------------------------------------------------------------


def test_result_code_equals_the_srv_constants() -> None:
    constants = srv_constants()
    assert constants, f"no int constants parsed from {SRV}"
    assert {code.name: code.value for code in ResultCode} == constants


@pytest.mark.ros
def test_result_code_equals_the_generated_module() -> None:
    srv = pytest.importorskip("arm_traj_interfaces.srv", reason="interfaces not built/sourced")
    response = srv.PlanTrajectory.Response
    generated = {name: getattr(response, name) for name in srv_constants()}
    assert generated == {code.name: code.value for code in ResultCode}


NUMERIC_CODE = re.compile(r"error_code\"?\]?\s*(==|!=)\s*\d")


def test_tests_and_benches_compare_error_codes_by_name() -> None:
    """A code compared as a number goes stale silently if the srv renumbers it; a name
    (ResultCode.INFEASIBLE) does not."""
    offenders = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for folder in ("test", "bench")
        for path in sorted((ROOT / folder).glob("*.py"))
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if NUMERIC_CODE.search(line)
    ]
    assert not offenders, "compare with ResultCode names:\n" + "\n".join(offenders)


# -- choice lists ---------------------------------------------------------------------------


def test_the_request_choice_fields_come_from_config() -> None:
    # The usual five at least; any choice parameter named like a request field joins them.
    assert {"motion", "profile", "optimizer", "fitness", "objective"} <= set(REQUEST_CHOICES)
    request_fields = set(PlanRequest.__dataclass_fields__)
    for spec in cfg.PARAMETERS:
        if spec.choices is not None and spec.name in request_fields:
            assert REQUEST_CHOICES[spec.name] == spec.choices
            assert spec.default in spec.choices


@pytest.mark.parametrize("name", sorted(REQUEST_CHOICES))
def test_srv_comment_lists_every_choice(name: str) -> None:
    fields = srv_request_fields()
    assert name in fields, f"PlanTrajectory.srv has no request field '{name}'"
    kind, comment = fields[name]
    assert kind == "string", f"srv field {name} is {kind}, not string"
    quoted = set(QUOTED.findall(comment))
    missing = [choice for choice in REQUEST_CHOICES[name] if choice not in quoted]
    assert not missing, f"srv comment of '{name}' lacks {missing} (config.py lists them)"
    # And nothing stale: every quoted name is a choice of some request field ('' = parameter).
    known = {choice for choices in REQUEST_CHOICES.values() for choice in choices} | {""}
    assert quoted <= known, f"srv comment of '{name}' names {sorted(quoted - known)}"


def readme_request_rows() -> dict[str, str]:
    """Field name -> its row in README's request table (rows start with | `name` |)."""
    rows = {}
    for line in README.read_text(encoding="utf-8").splitlines():
        match = re.match(r"^\|\s*`([a-z_]+)`\s*\|(.*)\|\s*$", line)
        if match:
            rows.setdefault(match.group(1), match.group(2))
    return rows


@pytest.mark.parametrize("name", sorted(REQUEST_CHOICES))
def test_readme_request_table_lists_every_choice(name: str) -> None:
    rows = readme_request_rows()
    assert name in rows, f"README's request table has no row for '{name}'"
    named = set(re.findall(r"`([^`]+)`", rows[name]))
    missing = [choice for choice in REQUEST_CHOICES[name] if choice not in named]
    assert not missing, f"README's '{name}' row lacks {missing} (config.py lists them)"


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


@pytest.mark.parametrize("name", sorted(REQUEST_CHOICES))
def test_cli_flags_list_every_choice(name: str) -> None:
    commands = _subcommands(build_parser())
    flag = "--" + name.replace("_", "-")
    plan_flags = {o for action in commands["plan"]._actions for o in action.option_strings}
    assert flag in plan_flags, f"`plan` has no {flag}"
    for command, parser in commands.items():
        for action in parser._actions:
            if flag in action.option_strings:
                help_text = action.help or ""
                missing = [c for c in REQUEST_CHOICES[name] if c not in help_text]
                assert not missing, f"`{command} {flag}` help lacks {missing}"


def test_cli_passes_every_choice_flag_into_the_request(monkeypatch, capsys) -> None:
    from arm_traj_planner import cli

    seen = {}

    def fake_plan(request, config):
        seen.update({name: getattr(request, name) for name in REQUEST_CHOICES})
        raise cli.PlanningError("stop here")

    monkeypatch.setattr(cli, "plan", fake_plan)
    argv = ["plan", "--start", "0", "0", "0", "0", "--json"]
    for name, choices in REQUEST_CHOICES.items():
        argv += ["--" + name.replace("_", "-"), choices[-1]]
    cli.main(argv)
    capsys.readouterr()
    assert seen == {name: choices[-1] for name, choices in REQUEST_CHOICES.items()}


# -- labels ---------------------------------------------------------------------------------

DOCUMENTS = ("README.md", "ARCHITECTURE.md", "msg_defs/srv/PlanTrajectory.srv")


def _texts() -> dict[str, str]:
    paths = [ROOT / name for name in DOCUMENTS] + sorted((ROOT / "arm_traj_planner").glob("*.py"))
    return {str(path.relative_to(ROOT)): path.read_text(encoding="utf-8") for path in paths}


def test_labels_say_what_the_code_does() -> None:
    """Eq. 27 is printed as a min over the axes and minimised as a max: the min-max reading,
    not "as written"; the least peak jerk is 32D/T^3; the impact objective is a peak ratio,
    not Table 1's average in deg/s^3."""
    for name, text in _texts().items():
        flat = " ".join(text.split())
        assert not re.search(r"Eq\. 27[^.;]{0,20}as written", flat), name
        assert "32D/T^2" not in flat, name
    objectives_doc = " ".join((ROOT / "arm_traj_planner" / "objectives.py").read_text().split())
    assert "min-max reading" in objectives_doc
    assert "average impact" in objectives_doc and "deg/s^3" in objectives_doc
    readme = " ".join(README.read_text(encoding="utf-8").split())
    assert "min-max reading" in readme and "deg/s^3" in readme
