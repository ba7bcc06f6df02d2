"""Bad input to the model loader gets clear messages."""
import math
import shutil

import pytest

from sim.core.model import (
    GENERATED_DIR,
    ModelNotGeneratedError,
    StaleModelError,
    load_model,
)


@pytest.mark.parametrize("name, value", [("m1", 0.0), ("l2", -0.5), ("g", math.nan),
                                         ("m2", math.inf), ("mp", -1.0)])
def test_bad_parameter_names_it_and_its_value(name, value):
    with pytest.raises(ValueError, match=rf"{name} = {value!r}"):
        load_model("arm2", params={name: value})


def test_unknown_parameter_lists_choices():
    with pytest.raises(ValueError, match="unknown parameter.*m3.*choose from"):
        load_model("arm2", params={"m3": 1.0})


def test_missing_generated_says_run_make_derive(tmp_path):
    with pytest.raises(ModelNotGeneratedError, match="make derive"):
        load_model("arm2", root=tmp_path)


def test_stale_file_is_named(tmp_path):
    shutil.copytree(GENERATED_DIR / "arm2", tmp_path / "arm2")
    target = tmp_path / "arm2" / "G.casadi"
    target.write_bytes(target.read_bytes() + b"\n")
    with pytest.raises(StaleModelError, match="G.casadi"):
        load_model("arm2", root=tmp_path)


def test_wrong_shape_names_the_argument(arm2):
    with pytest.raises(ValueError, match="q must have 2 entries"):
        arm2.M([0.0, 0.0, 0.0])


def test_a_model_without_kinematics_says_derive_again(arm2):
    from sim.core.model import Model

    older = Model(arm2.name, arm2.n, arm2.p,
                  {k: f for k, f in arm2.functions.items() if k != "points"}, arm2.manifest)
    with pytest.raises(ModelNotGeneratedError, match="no points function .* derive it again"):
        older.points([0.0, 0.0])
