"""The reports' printed numbers ship with acs (acs/data/published.json): the copy is the transcription."""
from pathlib import Path

import pytest

from acs.experiments import published

SEEDS = Path(__file__).resolve().parents[2] / "shared" / "seeds" / "published.json"


def test_shipped_numbers_have_the_three_reports():
    data = published()
    assert {"000_rrr", "001_rpr", "002_irb1600"} <= set(data)
    assert data["000_rrr"]["gravity_torques"][0]["tau"] == [0, 358.7, 148.8]


@pytest.mark.skipif(not SEEDS.is_file(), reason="shared/seeds not beside this checkout")
def test_shipped_copy_equals_the_transcription():
    import json

    assert published() == json.loads(SEEDS.read_text(encoding="utf-8"))
