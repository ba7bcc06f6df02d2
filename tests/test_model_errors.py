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


def test_a_model_folder_in_the_current_folder_is_found_by_its_name(tmp_path, monkeypatch):
    """Issue 24: `armctl derive ... --out mymodel; armctl compare --model mymodel` said "no
    generated model named 'mymodel'" (only ./mymodel worked); the hints named `make derive`
    and `python -m derive --name`, which an installed armctl user cannot follow."""
    monkeypatch.chdir(tmp_path)
    shutil.copytree(GENERATED_DIR / "arm2", tmp_path / "mymodel")
    assert load_model("mymodel").n == 2
    assert load_model("arm3").n == 3  # a committed name still comes first
    with pytest.raises(ModelNotGeneratedError) as err:
        load_model("nosuch")
    assert "`armctl derive --urdf FILE --out DIR`" in str(err.value)
    assert "--name NAME" not in str(err.value) and "python -m derive" not in str(err.value)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ModelNotGeneratedError, match=r"`armctl derive --urdf FILE --out empty`"):
        load_model("./empty")
    target = tmp_path / "mymodel" / "G.casadi"
    target.write_bytes(target.read_bytes() + b"\n")
    with pytest.raises(StaleModelError, match=r"derive the model again \(`armctl derive \.\.\. "
                                              r"--out mymodel`"):
        load_model("mymodel")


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
