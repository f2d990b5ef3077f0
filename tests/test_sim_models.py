"""The four MJCF models and their muscle specs: naming, thesis values, eq. 2.3/2.4, bad input."""

from __future__ import annotations

import math
import shutil

import mujoco
import numpy as np
import pytest

from musclesim import resources
from musclesim.sim import ModelFileError, MuscleSet, Simulation, SpecError, load_model, read_spec, spec_path

MODELS = ["wrist_perturbator", "arm_1dof_ball", "arm_2dof_ball", "arm_2dof_reach"]
PI = math.pi
OBJS = [mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_SITE,
        mujoco.mjtObj.mjOBJ_TENDON, mujoco.mjtObj.mjOBJ_ACTUATOR, mujoco.mjtObj.mjOBJ_CAMERA,
        mujoco.mjtObj.mjOBJ_SENSOR, mujoco.mjtObj.mjOBJ_LIGHT, mujoco.mjtObj.mjOBJ_KEY]
COUNTS = {"mjOBJ_BODY": "nbody", "mjOBJ_JOINT": "njnt", "mjOBJ_GEOM": "ngeom", "mjOBJ_SITE": "nsite",
          "mjOBJ_TENDON": "ntendon", "mjOBJ_ACTUATOR": "nu", "mjOBJ_CAMERA": "ncam", "mjOBJ_SENSOR": "nsensor",
          "mjOBJ_LIGHT": "nlight", "mjOBJ_KEY": "nkey"}


@pytest.mark.parametrize("name", MODELS)
def test_model_compiles_cleanly_and_everything_is_named(name):
    model, path = load_model(name)
    assert path == resources.model_path(name)
    for obj in OBJS:
        n = getattr(model, COUNTS[obj.name])
        first = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0  # the world body
        unnamed = [i for i in range(first, n) if not mujoco.mj_id2name(model, obj, i)]
        assert not unnamed, f"{name}: unnamed {obj.name} {unnamed}"
    assert model.ncam >= 2
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=20)
    assert not data.warning.number.any()
    # the reference pose is the start pose: a reset lands there
    assert np.array_equal(model.qpos0, model.key_qpos[0])


def test_arm_parameters_are_the_thesis_values():
    m1, _ = load_model("arm_1dof_ball")
    assert m1.body("arm").mass[0] == 1.8 and m1.body("arm").inertia[1] == 0.015
    assert m1.body("ball").mass[0] == 1.0 and m1.body("ball").inertia[1] == 0.0008
    assert m1.opt.gravity[2] == -9.81
    assert m1.qpos0[0] == pytest.approx(PI / 2)
    m2, _ = load_model("arm_2dof_ball")
    assert m2.body("lower_arm").mass[0] == 0.4 and m2.body("lower_arm").inertia[1] == 0.013
    assert list(m2.dof_damping[:2]) == [0.3, 0.2]
    r, _ = load_model("arm_2dof_reach")
    assert not r.opt.gravity.any()
    d = mujoco.MjData(r)
    mujoco.mj_forward(r, d)
    assert np.allclose(d.site("hand").xpos, [0.0, 0.64 * math.sin(PI / 4), 0.0], atol=1e-12)
    # table A.2 moment arms (shoulder, elbow) with flexors negative
    arms = {"m1": (-0.03, 0), "m2": (0.03, 0), "m3": (0, -0.03), "m4": (0, 0.03), "m5": (-0.025, -0.04),
            "m6": (0.025, 0.04)}
    ms = MuscleSet(m2, read_spec(spec_path(resources.model_path("arm_2dof_ball"))), kind="hill_expanded")
    for b in ms.muscles:
        assert b.moment_arms.get("shoulder", 0) == arms[b.name][0]
        assert b.moment_arms.get("elbow", 0) == arms[b.name][1]


@pytest.mark.parametrize("kind", ["huxley", "hill_expanded", "hill_simple"])
def test_muscle_length_is_eq_2_4_and_width_is_eq_2_3(kind):
    sim = Simulation.load("arm_2dof_ball", kind=kind)
    lr = np.array([0.15, 0.15, 0.15, 0.15, 0.35, 0.35])
    assert np.allclose(sim.l_mtc(), lr, atol=1e-15)
    q1, q2 = PI / 2 + 0.2, -0.15
    sim.data.qpos[:2] = [q1, q2]
    mujoco.mj_forward(sim.model, sim.data)
    r1 = np.array([0.03, -0.03, 0, 0, 0.025, -0.025])
    r2 = np.array([0, 0, 0.03, -0.03, 0.04, -0.04])
    assert np.allclose(sim.l_mtc(), lr - r1 * (q1 - PI / 2) - r2 * (q2 - 0.0), atol=1e-15)
    widths = [b.muscle.params.fl_width for b in sim.muscles.muscles]
    # L_sh * (l_max - l_min), shoulder range pi, elbow range pi
    assert np.allclose(widths, 0.6 * PI * np.array([0.03, 0.03, 0.03, 0.03, 0.065, 0.065]), rtol=1e-14)
    if kind == "hill_simple":
        assert [b.muscle.params.l_t for b in sim.muscles.muscles] == [0.02] * 4 + [0.04] * 2
    assert [b.muscle.params.f_max for b in sim.muscles.muscles] == [2000, 2000, 900, 900, 600, 600]
    sim.close()


def test_initial_state_is_isometric_equilibrium_and_passive_torque_is_eq_2_45():
    sim = Simulation.load("arm_2dof_ball", kind="hill_expanded", activation=0.3)
    out = sim.outputs()
    assert np.allclose(out[:, 3], out[:, 1] + out[:, 2], rtol=1e-9)   # F_SE = F_CE + F_PE
    assert np.allclose(out[:, 6], 0.3)
    assert np.array_equal(sim.data.ctrl[:6], out[:, 0])               # ctrl = tension
    # eq. 2.45 at the start pose: shoulder 0.5 pi vs rest pi/3, elbow (absolute) 0.5 pi vs rest 0.5 pi
    t_sh = -10.0 / (math.exp(18) - 1) * (math.exp(18 / (PI / 2) * (PI / 6)) - 1)
    assert sim.data.ctrl[6] == pytest.approx(t_sh, rel=1e-12)
    assert sim.data.ctrl[7] == 0.0
    sim.close()


def test_overrides_reach_the_muscles():
    sim = Simulation.load("arm_1dof_ball", kind="huxley",
                          overrides={"*": {"l_ce_opt": 0.25432}, "m2": {"l_rest": 0.33, "n_bins": 1200}})
    p1, p2 = (b.muscle.params for b in sim.muscles.muscles)
    assert p1.l_ce_opt == p2.l_ce_opt == 0.25432 and p2.n_bins == 1200
    assert sim.l_mtc()[1] == pytest.approx(0.33)
    sim.close()


# ---- bad input -----------------------------------------------------------------------------------
def _copy_model(tmp_path, name="arm_1dof_ball"):
    for suffix in (".xml", ".muscles.toml"):
        shutil.copy(resources.models_dir() / f"{name}{suffix}", tmp_path / f"{name}{suffix}")
    return tmp_path / f"{name}.xml", tmp_path / f"{name}.muscles.toml"


def test_missing_model_file_names_what_exists():
    with pytest.raises(ModelFileError, match=r"no model named 'arm_3dof'.*arm_1dof_ball"):
        Simulation.load("arm_3dof")
    with pytest.raises(ModelFileError, match=r"nothere\.xml not found"):
        load_model("/tmp/nothere.xml")


def test_malformed_xml_names_the_file(tmp_path):
    xml, _ = _copy_model(tmp_path)
    xml.write_text(xml.read_text().replace("</tendon>", ""))
    with pytest.raises(ModelFileError, match=r"arm_1dof_ball\.xml: the MJCF does not compile"):
        Simulation.load(xml)


def test_spec_naming_a_missing_tendon(tmp_path):
    xml, toml = _copy_model(tmp_path)
    toml.write_text(toml.read_text().replace('tendon = "m2_extensor"', 'tendon = "m2_extensr"'))
    with pytest.raises(SpecError, match=r"arm_1dof_ball\.muscles\.toml: \[\[muscle\]\] 'm2': tendon = "
                                        r"'m2_extensr' does not exist.*m1_flexor, m2_extensor"):
        Simulation.load(xml)


def test_unknown_muscle_kind(tmp_path):
    xml, toml = _copy_model(tmp_path)
    with pytest.raises(SpecError, match=r"unknown muscle kind 'hux'; valid kinds: huxley"):
        Simulation.load(xml, kind="hux")
    toml.write_text(toml.read_text().replace('default_kind = "hill_expanded"', 'default_kind = "zajac"'))
    with pytest.raises(SpecError, match=r"muscles\.toml: \[model\]: default_kind = 'zajac'"):
        Simulation.load(xml)


def test_actuator_not_matching_the_spec(tmp_path):
    xml, toml = _copy_model(tmp_path)
    xml.write_text(xml.read_text().replace('<motor name="m2_extensor" tendon="m2_extensor" gear="-1"/>',
                                           '<motor name="m2_extensor" tendon="m2_extensor" gear="1"/>'))
    with pytest.raises(SpecError, match=r"\[\[muscle\]\] 'm2': actuator 'm2_extensor' does not match the spec: "
                                        r"gear must be -1"):
        Simulation.load(xml)
    xml2, toml2 = _copy_model(tmp_path)
    toml2.write_text(toml2.read_text().replace('actuator = "m1_flexor"', 'actuator = "m2_extensor"'))
    xml2.write_text(xml2.read_text().replace('gear="1"', 'gear="-1"'))
    with pytest.raises(SpecError, match=r"'m1': actuator 'm2_extensor' does not match the spec: it must act on "
                                        r"tendon 'm1_flexor'"):
        Simulation.load(xml2)


def test_bad_spec_values_and_keys(tmp_path):
    xml, toml = _copy_model(tmp_path)
    base = toml.read_text()
    toml.write_text(base.replace("l_rest = 0.32\n", "l_rest = -1\n", 1))
    with pytest.raises(SpecError, match=r"\[\[muscle\]\] 'm1': l_rest = -1: must be > 0"):
        read_spec(toml)
    toml.write_text(base.replace("f_max = 600.0", "f_max = -600.0", 1))
    with pytest.raises(SpecError, match=r"\[\[muscle\]\] 'm1': muscle kind 'hill_expanded': .*f_max"):
        Simulation.load(xml)
    toml.write_text(base.replace('name = "m2"', 'name = "m2"\ncolour = "red"'))
    with pytest.raises(SpecError, match=r"\[\[muscle\]\] 'm2': unknown key\(s\) colour"):
        read_spec(toml)
    toml.write_text(base)
    with pytest.raises(SpecError, match=r"overrides name unknown muscle\(s\) m9"):
        Simulation.load(xml, overrides={"m9": {"f_max": 1.0}})
