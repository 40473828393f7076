"""The shipped campaign (pipelines/scaled_hopper_campaign.toml on the tests that
data/make_campaign.py makes) runs as the README writes it."""

import importlib.util
import warnings
from pathlib import Path

import pytest

from hopperid.cli import build_parser
from hopperid.pipeline.settings import load_pipeline

ROOT = Path(__file__).parents[2]
PIPELINE = ROOT / "pipelines" / "scaled_hopper_campaign.toml"


def _maker():
    spec = importlib.util.spec_from_file_location("make_campaign", ROOT / "data" / "make_campaign.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_campaign_file_reads_the_folders_the_maker_writes():
    settings = load_pipeline(PIPELINE)
    (kind, pattern), = settings.campaign.tests
    assert kind == "dir:" and Path(pattern) == ROOT / "data" / "campaign" / "*"
    maker = _maker()
    parser = build_parser("simulate")
    for args in maker.commands():
        parsed = parser.parse_args(args)
        assert Path(parsed.out).parent.parent == Path("data/campaign")
        assert (ROOT / parsed.model).is_file() and (ROOT / parsed.setup).is_file()
    assert "python data/make_campaign.py" in (ROOT / "README.md").read_text()
    assert "hopperid campaign pipelines/scaled_hopper_campaign.toml" in (ROOT / "README.md").read_text()


@pytest.mark.slow
def test_the_shipped_campaign_runs_and_finds_the_wear(tmp_path):
    from hopperid.pipeline.campaign import run_campaign

    assert _maker().build(tmp_path / "campaign") == 0
    text = PIPELINE.read_text().replace('"../data/campaign/*/"', f'"{tmp_path}/campaign/*/"')
    text = text.replace('"../data/', f'"{ROOT}/data/')
    copy = tmp_path / "campaign.toml"
    copy.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error")           # a clean campaign warns nothing
        outcome = run_campaign(copy, tmp_path / "out", serial=True, use_cache=False, plots=False)
    assert [r.status for r in outcome.records] == ["ok"] * 5
    flagged = {t.item for t in outcome.trends if t.flagged}
    assert "support.c_z" in flagged           # 84 -> 76 kN/m over the five tests

