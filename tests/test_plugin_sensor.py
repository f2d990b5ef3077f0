"""``musclesim.sensor``: a muscle's outputs in MuJoCo's ``sensordata`` (musclesim.sim.plugin_sensor)."""

import mujoco
import numpy as np
import pytest

import musclesim  # noqa: F401 -- registers the plugins
from musclesim.sim.plugin import MuscleView

QUANT = "force l_ce v_ce activation stiffness mtc_length"


def _xml(sensors: str, integrator: str = "RK4", kind: str = "hill_expanded") -> str:
    return f"""<mujoco><option timestep="0.002" integrator="{integrator}"/>
<extension>
  <plugin plugin="musclesim.{kind}"><instance name="I"><config key="f_max" value="300 500"/></instance></plugin>
  <plugin plugin="musclesim.sensor"/>
</extension>
<worldbody><site name="a" pos="0 0 0"/><site name="c" pos="0.05 0 0"/>
  <body pos="0 0 -0.3"><joint name="j" type="slide" axis="0 0 1" damping="5"/><geom size=".02" mass="1"/>
    <site name="b"/></body></worldbody>
<tendon><spatial name="t1"><site site="a"/><site site="b"/></spatial>
        <spatial name="t2"><site site="c"/><site site="b"/></spatial></tendon>
<actuator><plugin name="m1" instance="I" tendon="t1"/><plugin name="m2" instance="I" tendon="t2"/>
  <motor name="drive" joint="j"/></actuator>
<sensor>{sensors}</sensor></mujoco>"""


def _sensor(name, actuator, quantities=None):
    q = f'<config key="quantities" value="{quantities}"/>' if quantities is not None else ""
    return (f'<plugin name="{name}" plugin="musclesim.sensor"><config key="actuator" value="{actuator}"/>{q}'
            f'</plugin>')


def _drive(m, d, k):
    d.ctrl[0] = 0.2 + 0.8 * (k > 20)
    d.ctrl[1] = 0.5 + 0.5 * np.sin(0.05 * k)
    d.ctrl[2] = 20.0 * np.sin(0.03 * k)


@pytest.mark.parametrize("integrator", ["RK4", "Euler", "implicitfast"])
def test_sensordata_is_what_muscleview_reads(integrator):
    m = mujoco.MjModel.from_xml_string(_xml(_sensor("s1", "m1", QUANT) + _sensor("s2", "m2", QUANT) +
                                            _sensor("f2", "m2") + '<actuatorfrc actuator="m2"/>', integrator))
    d = mujoco.MjData(m)
    assert list(m.sensor_dim) == [6, 6, 1, 1]
    views = [MuscleView(m, d, "m1"), MuscleView(m, d, "m2")]
    names = QUANT.split()
    moved = apart = top = 0.0
    for k in range(300):
        _drive(m, d, k)
        mujoco.mj_step(m, d)
        for i, v in enumerate(views):
            got = d.sensordata[6 * i:6 * i + 6]
            assert np.array_equal(got, [getattr(v, q) for q in names]), (k, i)
        assert d.sensordata[12] == views[1].force  # the default quantity is the force
        assert d.sensordata[13] == -views[1].force  # MuJoCo's own actuatorfrc sensor agrees
        if k % 50 == 49:  # mj_forward recomputes the sensors without advancing a muscle
            d.sensordata[:] = np.nan
            mujoco.mj_forward(m, d)
            for i, v in enumerate(views):
                assert np.array_equal(d.sensordata[6 * i:6 * i + 6], [getattr(v, q) for q in names]), (k, i)
        moved = max(moved, abs(views[1].v_ce))
        apart = max(apart, abs(views[0].force - views[1].force))  # two muscles of one instance, each its own
        top = max(top, views[1].force)
    assert moved > 1e-3 and apart > 1.0 and top > 10.0


def test_rollout_records_the_muscle_sensors_bit_for_bit():
    from mujoco import rollout

    m = mujoco.MjModel.from_xml_string(_xml(_sensor("s1", "m1", QUANT) + _sensor("s2", "m2", "force activation")))
    d = mujoco.MjData(m)
    n = 120
    ctrl = np.empty((n, m.nu))
    for k in range(n):
        _drive(m, d, k)
        ctrl[k] = d.ctrl
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x0, spec)
    serial = np.empty((n, m.nsensordata))
    for k in range(n):
        d.ctrl[:] = ctrl[k]
        mujoco.mj_step(m, d)
        serial[k] = d.sensordata
    datas = [mujoco.MjData(m) for _ in range(2)]
    _state, sens = rollout.rollout(m, datas, np.stack([x0, x0]), np.stack([ctrl, ctrl]), nstep=n)
    assert np.array_equal(sens[0], serial) and np.array_equal(sens[1], serial)
    assert serial[:, 0].max() > 1.0  # a force was recorded


@pytest.mark.parametrize("sensors,message", [
    (_sensor("s", "m1", "force lce"), "musclesim.sensor 's': key 'quantities' = 'force lce': unknown 'lce'; allowed:"),
    (_sensor("s", "nosuch"), "musclesim.sensor 's': key 'actuator' = 'nosuch': no actuator of that name"),
    (_sensor("s", "drive"), "musclesim.sensor 's': key 'actuator' = 'drive': not a musclesim muscle"),
    ('<plugin name="s" plugin="musclesim.sensor"/>', "missing config key 'actuator'"),
])
def test_a_bad_sensor_config_fails_with_one_line(sensors, message):
    with pytest.raises(ValueError) as exc:
        m = mujoco.MjModel.from_xml_string(_xml(sensors))
        mujoco.MjData(m)
    assert message in str(exc.value)
    assert "Traceback" not in str(exc.value)


def test_one_instance_for_two_sensors_is_refused():
    xml = _xml('<plugin name="s1" instance="S"/><plugin name="s2" instance="S"/>').replace(
        '<plugin plugin="musclesim.sensor"/>',
        '<plugin plugin="musclesim.sensor"><instance name="S"><config key="actuator" value="m1"/></instance></plugin>')
    with pytest.raises(ValueError, match="serves 2 sensors; give each musclesim.sensor its own"):
        mujoco.MjData(mujoco.MjModel.from_xml_string(xml))


def test_a_sensor_changes_no_muscle():
    """The same drive with and without sensors: plugin_state and qpos equal bit for bit."""
    runs = []
    for sensors in ("", _sensor("s1", "m1", QUANT) + _sensor("s2", "m2")):
        m = mujoco.MjModel.from_xml_string(_xml(sensors))
        d = mujoco.MjData(m)
        trace = []
        for k in range(200):
            _drive(m, d, k)
            mujoco.mj_step(m, d)
            trace.append(np.concatenate([d.plugin_state, d.qpos]))
        runs.append(np.array(trace))
    a, b = runs
    assert a.shape == b.shape, (a.shape, b.shape)  # the sensor keeps no plugin state of its own
    assert np.array_equal(a, b)
    assert np.ptp(a[:, -1]) > 1e-3  # the body moved
