"""The bundled MJCF files: they compile, carry their header, name everything, and have cameras."""

import importlib
import json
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


FREE = "vectored_nozzle_aircraft_free"


def test_the_free_airframe_by_name_and_by_its_files_path_gives_the_same_answers(tmp_path):
    from conftest import in_process

    path = str(bundled.model_path(FREE))
    out = {}
    for how, model in (("name", FREE), ("path", path)):
        v, d, r = (tmp_path / f"{what}_{how}.json" for what in "vdr")
        for args in (("validate", model, "--json", str(v)),
                     ("design", model, "--controller", "pd-aircraft", "--json", str(d)),
                     ("run", model, "--controller", "pd-aircraft", "--duration-s", "1", "--quiet", "--json", str(r))):
            done = in_process(*args)
            assert done.returncode == 0, done.stderr
        out[how] = json.loads(v.read_text()), json.loads(d.read_text()), json.loads(r.read_text())
    (v_name, d_name, r_name), (v_path, d_path, r_path) = out["name"], out["path"]
    assert v_name.pop("model") == FREE and v_path.pop("model") == path
    assert v_name == v_path and d_name == d_path and r_name == r_path and r_name["stop"] == "finished"
    # the numbers are the airframe's: pitch/Z = -l / I about the CG (l = 5.4 m from the CG to the nozzle,
    # I = 4.2138e5 kg m^2, the file's header), a double integrator; the law is doc 000's PD on its pendulum,
    # whose P and D the document prints as -461049 N/rad and -312133 N s/rad
    assert v_name["pitch_over_Z"]["num"][0] == pytest.approx(-5.4 / 4.2138e5, rel=1e-9)
    assert v_name["hover_thrust_N"] == 148916.0
    assert d_name["model"] == "vectored_nozzle_aircraft"
    assert d_name["gains"]["P_N_per_rad"] == pytest.approx(-461049, rel=1e-5)
    assert d_name["gains"]["D_Ns_per_rad"] == pytest.approx(-312133, rel=1e-5)


def test_a_free_airframe_is_known_by_its_joints_not_its_name(tmp_path):
    from conftest import in_process

    text = bundled.model_path(FREE).read_text()
    renamed = text.replace('name="x"', 'name="fore"').replace('joint="x"', 'joint="fore"')
    renamed = renamed.replace('name="pitch"', 'name="nose"').replace('joint="pitch"', 'joint="nose"')
    path = tmp_path / "mine.xml"
    path.write_text(renamed)
    r = in_process("validate", str(path), "--json", "-")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["pitch_over_Z"]["num"][0] == pytest.approx(-5.4 / 4.2138e5, rel=1e-9)
    # another airframe (twice the mass and thrust) has no pendulum model of doc 000's to design on: refused
    heavier = renamed.replace('mass="15180"', 'mass="30360"').replace("148916", "297832")
    path.write_text(heavier)
    r = in_process("design", str(path), "--controller", "pd-aircraft")
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and str(path) in err[0] and "a free airframe" in err[0], r.stderr


def test_an_airframe_on_a_free_joint_is_refused_naming_the_joint_and_what_is_expected(tmp_path):
    from conftest import in_process

    text = bundled.model_path(FREE).read_text()
    planar = '<joint name="x" type="slide" axis="1 0 0"/>\n      <joint name="z" type="slide" axis="0 0 1"/>\n' \
             '      <joint name="pitch" type="hinge" axis="0 1 0"/>'
    sensors = '<jointpos name="x" joint="x"/>\n    <jointpos name="z" joint="z"/>\n' \
              '    <jointpos name="pitch" joint="pitch"/>'
    assert planar in text and sensors in text
    path = tmp_path / "free.xml"
    path.write_text(text.replace(planar, '<freejoint name="body"/>').replace(sensors, ""))
    for args in (("validate",), ("run", "--controller", "pd-aircraft", "--duration-s", "1", "--quiet")):
        r = in_process(args[0], str(path), *args[1:])
        err = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(err) == 1 and str(path) in err[0], r.stderr
        assert "joint 'body' is a free joint: a free airframe is modelled with a level slide" in err[0], r.stderr
