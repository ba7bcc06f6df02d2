"""generated/ is exactly what `make derive` produces from the current derive/."""
import json

import pytest

from derive.codegen.planar import source_sha256, write_model
from sim.core.model import GENERATED_DIR

# folder -> (links, where q1 = 0 points); the order of `make derive`
MODELS = {"arm2": (2, "horizontal"), "arm3": (3, "horizontal"),
          "arm2_hanging": (2, "hanging"), "arm2_upright": (2, "upright")}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_manifest_hash_matches_derive_sources(name):
    manifest = json.loads((GENERATED_DIR / name / "manifest.json").read_text())
    assert manifest["source_sha256"] == source_sha256(), (
        f"generated/{name} was derived from other derive/ sources; run `make derive`")


@pytest.mark.parametrize("name", sorted(MODELS))
def test_regenerating_reproduces_generated_bytes(name, tmp_path):
    out = tmp_path / name
    links, q1_zero = MODELS[name]
    write_model(links, out, q1_zero)
    committed = sorted(p.name for p in (GENERATED_DIR / name).iterdir())
    assert sorted(p.name for p in out.iterdir()) == committed
    for file in committed:
        assert (out / file).read_bytes() == (GENERATED_DIR / name / file).read_bytes(), file
