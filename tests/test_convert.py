"""musclesim.convert: MuJoCo's <muscle> actuators become musclesim plugin muscles on the same
transmission, with parameters mapped from the compiled model (docs/models.md, "MuJoCo's muscle ->
musclesim"); the CLI `musclesim convert` writes the result atomically and refuses bad input."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import musclesim
from musclesim.app import cli
from musclesim.sim import SpecError, plugin
from musclesim.sim.convert import KEEP, MIN_PASSIVE_SPAN, MIN_TENDON, convert_with_report, mujoco_muscles

# two muscles on spatial tendons over a hinge and a motor; 'flex' has force = -1 (F0 = scale / acc0)
ARM = """<mujoco><option timestep="0.002"/>
<worldbody><body name="upper"><geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="2"/>
<site name="o1" pos="0.03 0 -0.05"/><site name="o2" pos="-0.03 0 -0.05"/>
<body name="fore" pos="0 0 -0.3"><joint name="elbow" type="hinge" axis="0 1 0" range="-2 0.2" limited="true"/>
<geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.025" mass="1"/>
<site name="i1" pos="0.05 0 0.02"/><site name="i2" pos="0.05 0 -0.02"/></body></body></worldbody>
<tendon><spatial name="t_flex"><site site="o1"/><site site="i1"/></spatial>
<spatial name="t_ext"><site site="o2"/><site site="i2"/></spatial></tendon>
<actuator><muscle name="flex" tendon="t_flex" force="-1" scale="300" timeconst="0.015 0.05"/>
<muscle name="ext" tendon="t_ext" force="400" range="0.7 1.2" lmin="0.4" lmax="1.8" vmax="8" fpmax="1.5" fvmax="1.3"/>
<motor name="drive" joint="elbow" gear="2"/></actuator></mujoco>"""


def arm_spec():
    return mujoco.MjSpec.from_string(ARM)


def test_the_mapping_follows_the_model_card_formulas():
    spec = arm_spec()
    m0 = spec.compile()
    out, maps = convert_with_report(spec, "hill_expanded")
    by = {mp.muscle.name: mp for mp in maps}
    assert set(by) == {"flex", "ext"}
    for name in ("flex", "ext"):
        i = m0.actuator(name).id
        g, lr = m0.actuator_gainprm[i], m0.actuator_lengthrange[i]
        v = by[name].values
        L0 = (lr[1] - lr[0]) / (g[1] - g[0])
        f0 = g[2] if g[2] > 0 else g[3] / m0.actuator_acc0[i]
        assert v["f_max"] == pytest.approx(f0, rel=1e-12)
        assert v["l_ce_opt"] == pytest.approx(L0, rel=1e-12)
        assert v["l_se_slack"] == pytest.approx(max(lr[0] - g[0] * L0, MIN_TENDON * L0), rel=1e-12)
        assert v["v_vm"] == pytest.approx(g[6] * L0, rel=1e-12)
        assert v["v_ml"] == g[8]
        assert (v["t_act"], v["t_deact"]) == tuple(m0.actuator_dynprm[i, :2])
        # fl_width: the least-squares Gaussian over the working range (no nearby width does better)
        work = by[name].muscle.working_range
        assert work[0] <= lr[0] and work[1] >= lr[1]
        lengths = np.linspace(*work, 201)
        target = np.array([-mujoco.mju_muscleGain(x, 0.0, lr, m0.actuator_acc0[i], g[:9]) for x in lengths]) / f0
        l_star = lr[0] + (1 - g[0]) * L0
        cost = lambda w: np.sum((np.exp(-((lengths - l_star) / w) ** 2) - target) ** 2)
        w = v["fl_width"]
        assert cost(w) <= min(cost(w * 1.001), cost(w * 0.999))
        # passive: zero at MuJoCo's L = 1; MuJoCo's force (mju_muscleBias) at L = (1 + lmax)/2 and lmax where
        # the lengthrange hardly reaches beyond L = 1, else the least-squares exponential over it
        pe = lambda l_ce, k, e0: f0 * math.expm1(k * (l_ce / v["l_pe_slack"] - 1) / e0) / math.expm1(k)
        mj = lambda L: -mujoco.mju_muscleBias(lr[0] + (L - g[0]) * L0, lr, m0.actuator_acc0[i], g[:9])
        k, e0 = v["pe_shape"], v["pe_strain"]
        assert v["l_pe_slack"] == pytest.approx(L0, rel=1e-12)
        assert pe(L0, k, e0) == pytest.approx(0.0, abs=1e-9 * f0) and mj(1.0) == 0.0
        if (g[0] + (work[1] - lr[0]) / L0 - 1.0) < MIN_PASSIVE_SPAN:
            assert pe(0.5 * (1 + g[5]) * L0, k, e0) == pytest.approx(mj(0.5 * (1 + g[5])), rel=1e-9)
            assert pe(g[5] * L0, k, e0) == pytest.approx(mj(g[5]), rel=1e-9)
            assert any("0.5 fpmax F0 at L = (1 + lmax)/2" in s for s in by[name].mapped)
        else:
            Ls = g[0] + (lengths - lr[0]) / L0
            Ls = Ls[Ls > 1]
            sse = lambda k_, e_: sum((pe(L * L0, k_, e_) - mj(L)) ** 2 for L in Ls)
            best = sse(k, e0)
            for dk, de in ((1.01, 1), (0.99, 1), (1, 1.01), (1, 0.99)):
                assert best <= sse(k * dk, e0 * de)
            assert best <= 1e-2 * sum(mj(L) ** 2 for L in Ls)
    assert by["flex"].values["f_max"] == pytest.approx(300.0 / m0.actuator_acc0[0], rel=1e-12)
    assert any("scale / acc0" in s for s in by["flex"].mapped)


def test_converted_actuators_keep_their_transmission_and_the_motor_is_left_alone():
    spec = arm_spec()
    m0 = spec.compile()
    m = musclesim.convert(spec, "huxley").compile()
    assert m.nu == 3 and m.na == 0                                  # no MuJoCo activation state left
    assert list(m.actuator_plugin[:2] >= 0) == [True, True] and m.actuator_plugin[2] == -1
    assert (m.actuator_trnid == m0.actuator_trnid).all() and (m.actuator_gear == m0.actuator_gear).all()
    assert m.actuator_gaintype[2] == m0.actuator_gaintype[2] and m.actuator_gear[2, 0] == 2
    assert (m.actuator_ctrlrange == m0.actuator_ctrlrange).all()
    assert spec.compile().na == 2                                   # the input spec is unchanged
    d = mujoco.MjData(m)
    d.ctrl[:] = [1.0, 0.0, 0.0]
    mujoco.mj_step(m, d, 200)
    mujoco.mj_forward(m, d)
    views = plugin.muscles(m, d)
    assert views["flex"].kind == "huxley" and views["flex"].force > 0
    assert d.actuator_force[0] == -views["flex"].force
    assert views["flex"].mtc_length == d.actuator_length[0]        # the same tendon as MuJoCo's muscle


def test_kinds_per_muscle_keep_and_overrides():
    spec = arm_spec()
    out, maps = convert_with_report(spec, {"flex": "hill_simple", "ext": KEEP}, {"flex": {"f_max": 123.0}})
    assert [mp.muscle.name for mp in maps] == ["flex"]
    m = out.compile()
    assert m.actuator_plugin[0] >= 0 and m.actuator_plugin[1] == -1
    assert m.actuator_dyntype[1] == mujoco.mjtDyn.mjDYN_MUSCLE
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    v = plugin.MuscleView(m, d, "flex")
    assert v.kind == "hill_simple" and v.params.f_max == 123.0 and v.params.tendon == "rigid"
    out = musclesim.convert(spec, {"*": "huxley_dm"})
    assert out.compile().nplugin == 1                               # one shared instance per kind


@pytest.mark.parametrize("kind, overrides, match", [
    ("hux", None, "kind = 'hux': allowed: huxley"),
    ({"nosuch": "huxley"}, None, "kind names 'nosuch', not a MuJoCo muscle"),
    ({"flex": "bad"}, None, "kind\\['flex'\\] = 'bad'"),
    ("huxley", {"ext": {"f_max": -1.0}}, "muscle 'ext' \\(huxley\\): .*f_max = -1.0 N: allowed range is \\(0, inf\\)"),
    ("huxley", {"ext": {"nosuch": 1}}, "unknown parameter\\(s\\) nosuch"),
    ("huxley", {"other": {"f_max": 1}}, "overrides names 'other'"),
])
def test_bad_input_is_one_clear_line(kind, overrides, match):
    with pytest.raises(SpecError, match=match) as info:
        convert_with_report(arm_spec(), kind, overrides)
    assert "\n" not in str(info.value)


def test_a_model_that_does_not_compile_is_one_line():
    bad = ARM.replace('range="0.7 1.2"', 'range="1 1"')
    with pytest.raises(SpecError, match="does not compile: Error: range.0.<range.1. required in muscle Element "
                                        "name 'ext'") as info:
        musclesim.convert(mujoco.MjSpec.from_string(bad))
    assert "\n" not in str(info.value)


def test_a_negative_implied_tendon_gets_a_length_offset_that_keeps_the_fibre_length():
    spec = arm_spec()
    m0 = spec.compile()
    (mm,) = [x for x in mujoco_muscles(m0) if x.name == "ext"]
    # L0 = 0.1 / 0.5 = 0.2 m: the tendon length lengthrange0 - 2 L0 = -0.2 m
    bad = ARM.replace('range="0.7 1.2"', 'range="2 2.5" lengthrange="0.2 0.3"')
    _, maps = convert_with_report(mujoco.MjSpec.from_string(bad), "hill_expanded")
    mp = [x for x in maps if x.muscle.name == "ext"][0]
    L0 = mp.muscle.L0
    assert mp.muscle.tendon_length == pytest.approx(-0.2, rel=1e-12) and L0 == pytest.approx(0.2, rel=1e-12)
    assert mp.values["l_se_slack"] == pytest.approx(MIN_TENDON * L0)
    # l_ce (rigid) = actuator length + offset - tendon = actuator length - MuJoCo's tendon length
    assert mp.length_offset - mp.values["l_se_slack"] == pytest.approx(-mp.muscle.tendon_length, rel=1e-12)
    assert any("length_offset" in a for a in mp.assumed)
    assert mm.L0 > 0


def run_cli(*argv):
    return cli.main([str(a) for a in argv])


def test_cli_writes_a_model_that_compiles_refuses_to_overwrite_and_takes_a_kinds_file(tmp_path, capsys):
    src = tmp_path / "arm.xml"
    src.write_text(ARM)
    out = tmp_path / "out.xml"
    assert run_cli("convert", src, "-o", out, "--kind", "huxley") == 0
    text = capsys.readouterr().out
    assert "flex: MuJoCo muscle -> musclesim.huxley" in text and "f_max = " in text and "2 muscle(s) converted" in text
    m = mujoco.MjModel.from_xml_path(str(out))
    assert (m.actuator_plugin >= 0).sum() == 2
    before = out.read_bytes()
    assert run_cli("convert", src, "-o", out) == 2
    err = capsys.readouterr().err
    assert "exists; add --force" in err and len(err.strip().splitlines()) == 1
    assert out.read_bytes() == before
    kinds = tmp_path / "kinds.toml"
    kinds.write_text('"*" = "hill_expanded"\next = "mujoco"\n[overrides.flex]\ntendon = "rigid"\n')
    assert run_cli("convert", src, "-o", out, "--kind", kinds, "--force", "--quiet") == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    assert list(m.actuator_plugin) == [0, -1, -1]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.xml", "kinds.toml", "out.xml"]  # no temp file


@pytest.mark.parametrize("args, match", [
    (["nosuch.xml"], "nosuch.xml: no such file"),
    (["{src}", "--kind", "nosuch.toml"], "--kind nosuch.toml: no such file"),
    (["{src}", "--kind", "hux"], "kind = 'hux'"),
    (["{src}", "--substeps", "x"], "--substeps x: allowed values"),
    (["{src}", "--substeps", "1", "--kind", "huxley"], "substeps = 1 at timestep 2 ms"),
    (["{bad}"], "not a MuJoCo model"),
])
def test_cli_bad_input(tmp_path, capsys, args, match):
    src, bad = tmp_path / "arm.xml", tmp_path / "bad.xml"
    src.write_text(ARM)
    bad.write_text("<mujoco><worldbody><nosuch/></worldbody></mujoco>")
    args = [a.format(src=src, bad=bad) for a in args]
    assert run_cli("convert", *args, "-o", tmp_path / "o.xml") == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.xml").exists()


def test_a_lengthrange_that_hardly_reaches_the_passive_part_takes_mujocos_passive_force_at_its_knots():
    spec = mujoco.MjSpec.from_string(ARM.replace('range="0.7 1.2"', 'range="0.6 1.02"'))
    m0 = spec.compile()
    _, maps = convert_with_report(spec, "huxley")
    mp = [x for x in maps if x.muscle.name == "ext"][0]
    mm, v = mp.muscle, mp.values
    assert mm.gain[0] + (mm.working_range[1] - mm.lengthrange[0]) / mm.L0 - 1 < MIN_PASSIVE_SPAN
    i, lr = mm.index, m0.actuator_lengthrange[mm.index]
    mj = lambda L: -mujoco.mju_muscleBias(lr[0] + (L - mm.gain[0]) * mm.L0, lr, m0.actuator_acc0[i], mm.bias)
    pe = lambda L: mm.force * math.expm1(v["pe_shape"] * (L * mm.L0 / v["l_pe_slack"] - 1) / v["pe_strain"]) / \
        math.expm1(v["pe_shape"])
    for L in (0.5 * (1 + mm.gain[5]), mm.gain[5]):
        assert pe(L) == pytest.approx(mj(L), rel=1e-9)
