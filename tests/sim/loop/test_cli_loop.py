"""The measured-data commands' edges: checks, and bad input named with its allowed values."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from typer.testing import CliRunner

from cli.main import app

runner = CliRunner()
MEASURED = Path(str(resources.files("sim").joinpath("data", "measured")))


def test_check_summarises_table6():
    result = runner.invoke(app, ["check", str(MEASURED / "table6_cg.json")])
    assert result.exit_code == 0 and "cg_table, 4 rows" in result.output


def test_check_names_the_broken_cell(tmp_path: Path):
    (tmp_path / "t.json").write_text((MEASURED / "table6_cg.json").read_text())
    text = (MEASURED / "table6_cg.csv").read_text().replace("0.801", "nan")
    (tmp_path / "table6_cg.csv").write_text(text)
    result = runner.invoke(app, ["check", str(tmp_path / "t.json")])
    assert result.exit_code == 2 and "table6_cg.csv:row 4:z_m" in result.output


def test_synth_refuses_an_unknown_effect_listing_the_names(tmp_path: Path):
    result = runner.invoke(app, ["synth", "--effect", "gremlins", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert "effect='gremlins'" in result.output and "clearance" in result.output
    assert not any(tmp_path.iterdir())


def test_diagnose_refuses_a_kind_it_cannot_diagnose():
    result = runner.invoke(app, ["diagnose", str(MEASURED / "thesis_modal.json"), "--json"])
    assert result.exit_code == 2 and "kind='modal_summary'" in result.output


def test_diagnose_job_kind_checks_its_spec_like_any_input():
    import json

    import pytest

    from sim.jobs import run_job
    from sim.limits import InputError

    with pytest.raises(InputError, match="dataset.metadata"):
        run_job("diagnose", {"stiffness_ratio": 1.0})
    meta = json.loads((MEASURED / "table6_cg.json").read_text())
    with pytest.raises(InputError, match="row 2:z_m"):
        run_job(
            "diagnose",
            {"dataset": {"metadata": meta, "csv": "platform_height_m,x_m,y_m,z_m\n1,0,0,x\n"}},
        )
