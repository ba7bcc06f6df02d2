"""generated/ is exactly what `make derive` produces from the current derive/."""
import json

import pytest

from derive.codegen import source_sha256, write_model
from sim.model import GENERATED_DIR

MODELS = {"arm2": 2, "arm3": 3}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_manifest_hash_matches_derive_sources(name):
    manifest = json.loads((GENERATED_DIR / name / "manifest.json").read_text())
    assert manifest["source_sha256"] == source_sha256(), (
        f"generated/{name} was derived from other derive/ sources; run `make derive`")


@pytest.mark.parametrize("name", sorted(MODELS))
def test_regenerating_reproduces_generated_bytes(name, tmp_path):
    out = tmp_path / name
    write_model(MODELS[name], out)
    committed = sorted(p.name for p in (GENERATED_DIR / name).iterdir())
    assert sorted(p.name for p in out.iterdir()) == committed
    for file in committed:
        assert (out / file).read_bytes() == (GENERATED_DIR / name / file).read_bytes(), file
