"""Synthesize a curb dataset with `scissorlift synth` and diagnose it with `scissorlift diagnose
--json`, as a user would: shared by the end-to-end loop tests (only they read truth.json)."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from cli.main import app
from sim.loop.effects import LIBRARY

runner = CliRunner()


def diagnose_synthetic(
    tmp: Path, effect: str, seed: int, *extra: str, duration: str = "5"
) -> tuple[dict, dict]:
    out = tmp / f"{effect}_{seed}"
    made = runner.invoke(
        app, ["synth", "--test", "curb", "--effect", effect, "--seed", str(seed),
              "--out", str(out), "--duration", duration, *extra],
    )  # fmt: skip
    assert made.exit_code == 0, made.output
    dataset = Path(made.output.strip().splitlines()[-1])
    assert "truth" not in dataset.read_text() and effect not in dataset.read_text()
    result = runner.invoke(app, ["diagnose", str(dataset), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.output[result.output.index("{") :])
    for chosen in report["selected"]:  # rule (c) holds on the interval the report states
        sizes = [p for p in LIBRARY[chosen["effect"]].parameters if p.size]
        assert any(
            not chosen["intervals"][p.name][0] <= p.null <= chosen["intervals"][p.name][1]
            for p in sizes
        ), chosen
    return report, json.loads((out / "truth.json").read_text())
