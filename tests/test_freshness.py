"""generated/ is exactly what `make derive` produces from the current derive/.

The manifests' ``source_sha256`` covers the derivation and code-generation modules (every
``*.py`` of ``derive/planar/``, ``derive/chain/``, ``derive/codegen/``), not the command line.
"""
import hashlib
import json
from pathlib import Path

import pytest

from derive.codegen.artifacts import source_sha256
from derive.codegen.planar import write_model
from sim.core.model import GENERATED_DIR

DERIVE = Path(__file__).resolve().parent.parent / "derive"

# folder -> (links, where q1 = 0 points); the order of `make derive`
MODELS = {"arm2": (2, "horizontal"), "arm3": (3, "horizontal"),
          "arm2_hanging": (2, "hanging"), "arm2_upright": (2, "upright")}


def test_source_hash_is_the_derivation_and_codegen_modules():
    """The definition, written out: relative path, NUL, bytes, NUL per module, in path order,
    over every ``*.py`` of derive/ but the top-level ``__init__.py`` and ``__main__.py``."""
    hashed = sorted(p.relative_to(DERIVE).as_posix() for p in DERIVE.rglob("*.py")
                    if p.parent != DERIVE)
    assert {name.split("/")[0] for name in hashed} == {"planar", "chain", "codegen"}
    assert {p.name for p in DERIVE.glob("*.py")} == {"__init__.py", "__main__.py"}
    digest = hashlib.sha256()
    for name in hashed:
        digest.update(name.encode() + b"\0" + (DERIVE / name).read_bytes() + b"\0")
    assert source_sha256() == digest.hexdigest()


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
