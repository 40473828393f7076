"""The test-setup file parser."""

import math

import pytest

from hopperid.errors import SetupFileError
from hopperid.ingest.setup import full_scales, load_setup

EXAMPLE = '''
[rig]
model = "data/models/scaled_hopper.toml"

[[sensor]]
name = "s1"
topic = "/rig/imu/s1"
body = "hopper"                       # or "rod"
position_m = [0.110, 0.260, -0.153]   # in the hopper frame, at rest
axes = ["x", "y", "z"]                # sensor axes as hopper axes; "-y" flips one

[[excitation]]
name = "magnet"                       # the electromagnet, between hopper and rod
topic = "/rig/force"
fields = ["wrench.force.x"]
dof = "x2"

[[excitation]]
name = "hammer"                       # an instrumented hammer: a force vector at a point
topic = "/rig/hammer"
fields = ["wrench.force.x", "wrench.force.y", "wrench.force.z"]
body = "hopper"
point_m = [0.10, 0.20, 0.30]
'''


def _load(tmp_path, text):
    path = tmp_path / "setup.toml"
    path.write_text(text)
    return load_setup(path)


def test_the_documented_example_parses_exactly(tmp_path):
    beside = tmp_path / "data/models/scaled_hopper.toml"
    beside.parent.mkdir(parents=True)
    beside.write_text("")
    s = _load(tmp_path, EXAMPLE)
    assert s.model == beside.resolve()
    (s1,) = s.sensors
    assert (s1.name, s1.topic, s1.body, s1.position_m, s1.axes) == ("s1", "/rig/imu/s1", "hopper", (0.110, 0.260, -0.153), ("x", "y", "z"))
    assert s1.fields == ("linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z")
    assert math.isnan(s1.full_scale_m_s2) and full_scales(s) == {}
    magnet, hammer = s.excitations
    assert (magnet.dof, magnet.point_m, magnet.body) == ("x2", (), "")
    assert (hammer.body, hammer.point_m, hammer.axes) == ("hopper", (0.10, 0.20, 0.30), ("x", "y", "z"))
    assert s.topics == ("/rig/imu/s1", "/rig/force", "/rig/hammer")


def test_optional_sensor_keys(tmp_path):
    text = EXAMPLE.replace('axes = ["x", "y", "z"]                # sensor', 'axes = ["-y", "x", "z"]\nfull_scale_m_s2 = 50\nnoise_density_m_s2_rt_hz = 1e-3\nbits = 16\n#')
    s = _load(tmp_path, text)
    assert s.sensors[0].axes == ("-y", "x", "z") and s.sensors[0].bits == 16
    assert full_scales(s) == {"/rig/imu/s1": dict.fromkeys(s.sensors[0].fields, 50.0)}


def test_tolerances_default_for_all_and_per_sensor(tmp_path):
    # documented defaults: 2 % sensitivity, 0.5 ms delay; [rig] sets every sensor's, a
    # sensor its own
    s1 = _load(tmp_path, EXAMPLE).sensors[0]
    assert (s1.sensitivity_tolerance, s1.delay_tolerance_s) == (0.02, 0.0005)
    text = EXAMPLE.replace('model = "data/models/scaled_hopper.toml"',
                           'model = "data/models/scaled_hopper.toml"\nsensitivity_tolerance = 0.01'
                           '\ndelay_tolerance_s = 2e-4')
    text += text[text.index("[[sensor]]"):text.index("[[excitation]]")].replace(
        's1', 's2').replace('axes = ["x", "y", "z"] ', 'axes = ["x", "y", "z"]\nsensitivity_tolerance = 0.05\n')
    a, b = _load(tmp_path, text).sensors
    assert (a.sensitivity_tolerance, a.delay_tolerance_s) == (0.01, 2e-4)
    assert (b.sensitivity_tolerance, b.delay_tolerance_s) == (0.05, 2e-4)


@pytest.mark.parametrize("old,new,message", [
    ('body = "hopper"                       # or "rod"', 'body = "hopper"\ncolour = "red"', r"sensor\[0\]\.colour: unknown key"),
    ('axes = ["x", "y", "z"] ', 'axes = ["x", "q", "z"] ', r"sensor\[0\]\.axes\[1\]: 'q' is not one of x, y, z, -x, -y, -z"),
    ('axes = ["x", "y", "z"] ', 'axes = ["x", "-x", "z"] ', r"sensor\[0\]\.axes: must be 3 distinct hopper axes"),
    ("position_m = [0.110, 0.260, -0.153]", "position_m = [0.110, 0.260]", r"sensor\[0\]\.position_m: must be 3 numbers"),
    ('dof = "x2"', 'dof = "x2"\npoint_m = [0, 0, 0]', r"excitation\[0\]: give either dof .* not both"),
    ('name = "hammer"', 'name = "magnet"', r"excitation\[1\]\.name: duplicate name 'magnet' \(also in excitation\[0\]\.name\)"),
    ('topic = "/rig/hammer"', 'topic = "/rig/force"', r"excitation\[1\]\.topic: duplicate topic '/rig/force'"),
    ('[rig]', '[rigg]', r"rigg: unknown key"),
    ('model = "data/models/scaled_hopper.toml"', 'model = 3', r"rig\.model: must be str"),
])
def test_bad_files_name_the_file_and_key(tmp_path, old, new, message):
    assert old in EXAMPLE
    with pytest.raises(SetupFileError, match=rf"setup\.toml: {message}"):
        _load(tmp_path, EXAMPLE.replace(old, new, 1))


def test_invalid_toml(tmp_path):
    with pytest.raises(SetupFileError, match=r"setup\.toml: not valid TOML"):
        _load(tmp_path, "[rig\n")


def test_model_path_falls_back_to_the_working_directory(tmp_path, monkeypatch):
    # a setup written for the repository root, kept elsewhere: rig.model is found from the cwd
    root = tmp_path / "repo"
    (root / "data/models").mkdir(parents=True)
    (root / "data/models/scaled_hopper.toml").write_text("")
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(root)
    s = _load(tmp_path / "elsewhere", EXAMPLE)
    assert s.model == (root / "data/models/scaled_hopper.toml").resolve()
