"""The campaign on a Ray cluster (a local one, ``--ray auto``) gives the same ``campaign.json``
as local worker processes: the executor changes where runs go, never what they draw."""

from __future__ import annotations

from pathlib import Path

import ray  # noqa: F401  (a broken install must fail, not skip)
from lissom.cli import main


def test_ray_gives_the_same_campaign_as_local_workers(tmp_path: Path) -> None:
    common = ["campaign", "--n", "4", "--seed", "77", "--quiet"]
    assert main(common + ["--workers", "2", "--out", str(tmp_path / "local")]) in (0, 1)
    assert main(common + ["--ray", "auto", "--out", str(tmp_path / "ray")]) in (0, 1)
    local = (tmp_path / "local" / "campaign.json").read_text()
    assert local == (tmp_path / "ray" / "campaign.json").read_text()
    assert '"executor": "ray auto"' in (tmp_path / "ray" / "timing.json").read_text()
