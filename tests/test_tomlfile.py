"""One TOML reader: every input file kind names the file the same way when it is not
TOML or not UTF-8 (its own error class, so callers catch what they did before)."""

import pytest

from hopperid.design.catalogue import read_catalogue
from hopperid.errors import DesignError, ModelFileError, PipelineFileError, SetupFileError
from hopperid.ingest import load_setup
from hopperid.model import read_model
from hopperid.pipeline.settings import load_pipeline

LOADERS = [(read_model, ModelFileError), (load_setup, SetupFileError),
           (load_pipeline, PipelineFileError), (read_catalogue, DesignError)]


@pytest.mark.parametrize("load, error", LOADERS)
def test_not_toml_and_not_utf8_name_the_file(tmp_path, load, error):
    broken = tmp_path / "broken.toml"
    broken.write_text("[model\nname = 1\n")
    with pytest.raises(error, match=r"broken\.toml: not valid TOML: "):
        load(broken)
    latin = tmp_path / "latin.toml"
    latin.write_bytes("# é\n".encode("latin-1"))
    with pytest.raises(error, match=r"latin\.toml: not UTF-8 text \(byte 2: .*save the file"):
        load(latin)
