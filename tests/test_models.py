"""The bundled MJCF files: they compile, carry their header, name everything, and have cameras."""

import importlib
import re
import tomllib
from pathlib import Path

import mujoco
import pytest

import invpend_mj
from invpend_mj.model import bundled


@pytest.mark.parametrize("name", list(bundled.MODELS))
def test_bundled_model_compiles_with_header_names_and_cameras(name):
    path = bundled.model_path(name)
    text = path.read_text()
    header = text.split("-->")[0]
    for word in ("Units", "Signs", "Integrator", ".txt"):  # docs/models.md: what, source, units, signs
        assert word in header, f"{name}: header lacks {word!r}"
    assert '<compiler angle="radian"' in text
    model = bundled.load_model(name)
    for obj, count in ((mujoco.mjtObj.mjOBJ_JOINT, model.njnt), (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
                       (mujoco.mjtObj.mjOBJ_CAMERA, model.ncam), (mujoco.mjtObj.mjOBJ_BODY, model.nbody)):
        for i in range(1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0, count):
            assert mujoco.mj_id2name(model, obj, i), f"{name}: unnamed {obj.name} #{i}"
    cams = {model.camera(i).name: model.cam_mode[i] for i in range(model.ncam)}
    assert cams.get("follow") == mujoco.mjtCamLight.mjCAMLIGHT_TRACK  # follows the cart or airframe
    assert all(model.actuator_ctrllimited), "every actuator has a ctrlrange"
    assert not re.search(r"<!--[^>]*<(body|geom|joint)", text.split("-->", 1)[1]), "no commented-out XML"


def test_every_source_package_is_installed():
    """pyproject's package list names every folder of modules (a missing one installs silently without it)."""
    root = Path(__file__).resolve().parents[1]
    listed = set(tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {"invpend_mj." + ".".join(p.parent.relative_to(root / "invpend_mj").parts)
             for p in (root / "invpend_mj").rglob("__init__.py")}
    found = {f.rstrip(".") for f in found}
    assert found <= listed
    for name in found:  # and the installed package has them
        importlib.import_module(name)
    assert Path(invpend_mj.__file__).parent.joinpath("app", "reproduce", "claims.py").is_file()
