"""The committed SDFormat model is the generated one, parses, and is found after install."""

import xml.etree.ElementTree as ET

import pytest

from antenna_drake import sdf_model
from antenna_drake.config.scenario import load_scenario


def test_committed_sdf_equals_regenerated(scenario_k1):
    committed = sdf_model.default_sdf_path().read_text()
    assert sdf_model.generate_sdf(scenario_k1) == committed, (
        "sdf/antenna_6ups.sdf is stale: run `antenna-drake export-sdf --out sdf/antenna_6ups.sdf --force`"
    )


def test_derived_scenarios_share_the_committed_model():
    base = sdf_model.generate_sdf(load_scenario("paper_k1"))
    for name in ("paper_k2", "paper_10t"):
        # Only the header comment (scenario name) differs: stiffness and payload are added in Python.
        other = sdf_model.generate_sdf(load_scenario(name))
        assert other.splitlines()[5:] == base.splitlines()[5:]


def test_default_sdf_structure():
    root = ET.parse(sdf_model.default_sdf_path()).getroot()
    joints = root.findall("./model/joint")
    assert sum(j.get("type") == "universal" for j in joints) == 6
    assert sum(j.get("type") == "prismatic" for j in joints) == 6
    bushings = root.findall("./model/{http://drake.mit.edu}linear_bushing_rpy")
    assert len(bushings) == 6
    for b in bushings:
        torque_k = b.find("{http://drake.mit.edu}bushing_torque_stiffness").text.split()
        assert [float(x) for x in torque_k] == [0.0, 0.0, 0.0]  # spherical joints


def test_default_sdf_parses_in_drake():
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from antenna_drake.plant import configure_parser

    plant = MultibodyPlant(0.0)
    configure_parser(Parser(plant)).AddModels(url=sdf_model.DEFAULT_SDF_URL)
    plant.Finalize()
    types = [plant.get_joint(j).type_name() for j in plant.GetJointIndices()]
    assert types.count("universal") == 6 and types.count("prismatic") == 6
    assert plant.num_actuators() == 6


def test_corrupt_sdf_gives_clear_error(tmp_path, scenario_k1):
    import dataclasses

    from antenna_drake.config.scenario import ScenarioError
    from antenna_drake.plant import build_plant

    bad = tmp_path / "bad.sdf"
    bad.write_text("<sdf version='1.9'><model name='x'><link name='platform'>")
    s = dataclasses.replace(scenario_k1, model=dataclasses.replace(scenario_k1.model, sdf_url=str(bad)))
    with pytest.raises(ScenarioError, match=r"model.sdf_url = .*bad.sdf.*cannot be parsed"):
        build_plant(s)
    missing = dataclasses.replace(scenario_k1, model=dataclasses.replace(scenario_k1.model, sdf_url=str(tmp_path / "no.sdf")))
    with pytest.raises(ScenarioError, match=r"model.sdf_url"):
        build_plant(missing)


def test_shipped_model_is_used_only_when_it_describes_the_scenario(scenario_k1, tmp_path):
    import dataclasses

    import numpy as np

    from antenna_drake.config.scenario import ScenarioError
    from antenna_drake.plant import build_plant
    from antenna_drake.sdf_model import DEFAULT_SDF_URL, write_sdf

    assert scenario_k1.model.sdf_url == DEFAULT_SDF_URL
    assert build_plant(scenario_k1).sdf_source == DEFAULT_SDF_URL
    other = dataclasses.replace(scenario_k1, home_height_m=1.3)  # geometry differs from the committed file
    ap = build_plant(other)  # generated from the scenario, not refused
    assert ap.sdf_source == "generated from scenario"
    ctx = ap.plant.CreateDefaultContext()
    ap.set_pose(ctx, other.home_pose)
    assert np.max(np.abs(ap.bushing_deflections(ctx))) < 1e-12  # the loops close at the new home pose
    # A model file of the user's own that does not describe the scenario is refused.
    own = write_sdf(scenario_k1, tmp_path / "own.sdf")
    mine = dataclasses.replace(other, model=dataclasses.replace(other.model, sdf_url=str(own)))
    with pytest.raises(ScenarioError, match="does not describe scenario"):
        build_plant(mine)


def test_every_package_of_the_source_tree_is_installed():
    """pyproject.toml lists every package folder (a missing one breaks `pip install .`)."""
    import pathlib
    import tomllib

    repo = pathlib.Path(__file__).resolve().parent.parent
    listed = set(tomllib.loads((repo / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(repo).parts) for p in (repo / "antenna_drake").rglob("__init__.py")}
    assert found - listed == set()


@pytest.mark.slow
def test_model_found_after_non_editable_install(tmp_path):
    """`pip install .` (no -e) into a fresh target must ship the SDF and scenarios."""
    import os
    import pathlib
    import subprocess
    import sys

    repo = pathlib.Path(__file__).resolve().parent.parent
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                    "--target", str(target), str(repo)], check=True, capture_output=True)
    code = (
        "import antenna_drake, sys; from antenna_drake.sdf_model import default_sdf_path;"
        "from antenna_drake.plant import build_plant; from antenna_drake.config.scenario import load_scenario;"
        "p = default_sdf_path(); assert p.is_file(), p; assert 'site' in antenna_drake.__file__;"
        "ap = build_plant(load_scenario('paper_10t'), series_elastic=True);"
        "from antenna_drake.cli import make_parser; make_parser();"
        "import antenna_drake.config.run, antenna_drake.sweep, antenna_drake.control.controllers; print(p)"
    )
    env = dict(os.environ, PYTHONPATH=str(target))
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, check=True, capture_output=True, text=True)
    assert str(target) in out.stdout
