"""The bad-input corpus: every case gives an error that names the field (or option) and the allowed range.

Three kinds of case: scenario YAML (over paper_k1), command lines (exit status 2, one message, no
traceback) and public-API calls. Each asserts the message, not only the exception type.
"""

import dataclasses

import numpy as np
import pytest

from antenna_drake.cli import main
from antenna_drake.config.scenario import ScenarioError, load_scenario, scenario_from_yaml_string

YAML_CASES = [
    ("platform: {mass_kg: 0.0}", r"platform\.mass_kg = 0 kg must be > 0 \(allowed range \(0, 1e\+06\] kg\)"),
    ("platform: {mass_kg: -62.0}", r"platform\.mass_kg = -62 kg must be > 0"),
    ("upper_link: {mass_kg: .nan}", r"upper_link\.mass_kg = nan must be a finite number"),
    ("lower_link: {mass_kg: -.inf}", r"lower_link\.mass_kg = -inf must be a finite number"),
    ("payload: {mass_kg: .nan}", r"payload\.mass_kg = nan must be a finite number"),
    ("home_height_m: 0.0", r"home_height_m = 0 m must be > 0"),
    ("home_height_m: .inf", r"home_height_m = inf must be a finite number"),
    ("layout: {platform_radius_m: -0.5}", r"layout\.platform_radius_m = -0.5 m must be > 0"),
    ("lower_link: {com_offset_m: -0.1}", r"lower_link\.com_offset_m = -0.1 m must be >= 0"),
    ("upper_link: {com_offset_m: 2.0}", r"upper_link\.com_offset_m = 2 m is longer than the longest leg .* allowed range \[0, 1\.6\] m"),
    ("platform: {inertia_kg_m2: [17.0, 10.0, 0.0, 0.0, 0.0, 0.0]}", r"platform\.inertia_kg_m2 .* not positive definite"),
    ("upper_link: {inertia_kg_m2: [0.04, 0.04, 0.1, 0.0, 0.0, 0.0]}", r"upper_link\.inertia_kg_m2 .* triangle inequality: largest principal moment 0\.1 > sum of the other two 0\.08"),
    ("payload: {mass_kg: 10.0, inertia_kg_m2: [1.0, 1.0, 1.0, 5.0, 0.0, 0.0]}", r"payload\.inertia_kg_m2 .* not positive definite"),
    ("platform: {inertia_kg_m2: [1.0, 2.0]}", r"platform\.inertia_kg_m2 must be a list of 6 numbers"),
    ("legs: {stiffness_n_per_m: 0.0}", r"legs\.stiffness_n_per_m = 0 N/m must be > 0 \(allowed range \(0, 1e\+15\] N/m\)"),
    ("legs: {damping_n_s_per_m: -1.0}", r"legs\.damping_n_s_per_m = -1 N s/m must be >= 0"),
    ("legs: {length_min_m: 1.6, length_max_m: 1.6}", r"legs\.length_min_m = 1\.6 m must be < legs\.length_max_m = 1\.6 m \(stroke limits inverted or empty\)"),
    ("legs: {length_min_m: 2.0, length_max_m: 1.0}", r"legs\.length_min_m = 2 m must be < legs\.length_max_m = 1 m"),
    ("legs: {force_limit_n: 0.0}", r"legs\.force_limit_n = 0 N must be > 0"),
    ("bushing: {force_stiffness_n_per_m: -1.0e10}", r"bushing\.force_stiffness_n_per_m = -1e\+10 N/m must be > 0"),
    ("bushing: {force_damping_n_s_per_m: -1.0}", r"bushing\.force_damping_n_s_per_m = -1 N s/m must be >= 0"),
    ("limits: {spherical_angle_limit_deg: 0.0}", r"limits\.spherical_angle_limit_deg = 0 deg is outside the allowed range \(0, 90\) deg"),
    ("limits: {max_jacobian_condition: 0.5}", r"limits\.max_jacobian_condition = 0\.5 must be > 1 \(allowed range \(1, inf\)\)"),
    ("limits: {max_jacobian_condition: 2.0}", r"home_height_m = 1\.25 m: the initial position is outside the workspace \(Jacobian condition number .* exceeds the limit 2"),
    ("legs: {length_max_m: 1.2}", r"initial position is outside the workspace \(leg 1 length 1\.2998 m is outside the stroke \[1, 1\.2\] m"),
    ("gravity_m_s2: [0.0, .nan, -9.81]", r"gravity_m_s2\[1\] = nan must be a finite number"),
    ("layout: {base_joints_m: [[0, 0, 0], [0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]}", r"base joints \(A_i\): joints 1 and 2 are 0 m apart; joints must be at least 0\.001 m apart"),
    ("layout: {platform_joints_m: [[0, 0, 0], [0.1, 0.1, 0], [0.2, 0.2, 0], [0.3, 0.3, 0], [0.4, 0.4, 0], [0.5, 0.5, 0]]}", r"platform joints \(B_i\): the six joints are collinear"),
    ("layout: {base_joints_m: [[1, 0, 0], [0, 1, 0]]}", r"layout\.base_joints_m must be empty or 6 rows of \[x, y, z\] m"),
    ("legs: {stiffnes_n_per_m: 2.0e7}", r"unknown key 'legs\.stiffnes_n_per_m'; did you mean 'legs\.stiffness_n_per_m'\? \(unknown keys are rejected; section 'legs' accepts: stiffness_n_per_m, "),
    ("colour: red", r"unknown key 'colour' \(unknown keys are rejected; the top level accepts: name, "),
    ("- 1.0", r"must be a YAML mapping of keys to values; got list"),
    ("legs: {stiffness_n_per_m: stiff}", r"wrong type: could not convert string to float: 'stiff'"),
    ("legs: [stiffness_n_per_m: 1", r"scenario YAML: malformed YAML: while parsing a flow sequence .* line 1, column 7"),
    # Every section, every bound.
    ("actuator: {rotor_inertia_kg_m2: 0.0}", r"actuator\.rotor_inertia_kg_m2 = 0 kg m\^2 must be > 0 \(allowed range \(0, 1000\] kg m\^2\)"),
    ("actuator: {gear_ratio: 1.0e5}", r"actuator\.gear_ratio = 100000 is outside the allowed range \[0\.001, 10000\]"),
    ("actuator: {screw_lead_m: 2.0}", r"actuator\.screw_lead_m = 2 m is outside the allowed range \[1e-05, 1\] m"),
    ("actuator: {coulomb_smoothing_speed_m_s: 0.0}", r"actuator\.coulomb_smoothing_speed_m_s = 0 m/s is outside the allowed range \[1e-07, 1\] m/s"),
    ("actuator: {speed_limit_m_s: 0.0}", r"actuator\.speed_limit_m_s = 0 m/s is outside the allowed range \[0\.0001, 100\] m/s"),
    ("actuator: {drive_time_constant_s: 10.0}", r"actuator\.drive_time_constant_s = 10 s is outside the allowed range \[1e-06, 1\] s"),
    ("actuator: {rotor_inertia_kg_m2: 1000.0, screw_lead_m: 1.0e-5}", r"actuator: reflected mass .* is outside the allowed range \[1e-06, 1e\+09\] kg"),
    ("actuator: {viscous_friction_n_s_per_m: -1.0}", r"actuator\.viscous_friction_n_s_per_m = -1 N s/m must be >= 0"),
    ("leg_model: rigid", r"leg_model = 'rigid' is not allowed \(allowed: series_elastic, ideal_force\)"),
    ("bushing: {force_stiffness_n_per_m: 1.0e16}", r"bushing\.force_stiffness_n_per_m = 1e\+16 N/m is outside the allowed range \(0, 1e\+15\] N/m"),
    ("limits: {universal_angle_limit_deg: 90.0}", r"limits\.universal_angle_limit_deg = 90 deg is outside the allowed range \(0, 90\) deg"),
    ("limits: {max_jacobian_condition: .nan}", r"limits\.max_jacobian_condition = nan must be a finite number"),
    ("gravity_m_s2: [0.0, 0.0, -200.0]", r"gravity_m_s2\[2\] = -200 m/s\^2 is outside the allowed range \[-100, 100\] m/s\^2"),
    ("gravity_m_s2: [0.0, -9.81]", r"gravity_m_s2 must be a list of 3 numbers; got \[0\.0, -9\.81\]"),
    ("payload: {mass_kg: 0.0, inertia_kg_m2: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]}", r"a payload without mass has no inertia"),
    ("payload: {mass_kg: 10.0, inertia_kg_m2: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0], com_m: [0.0, 0.0, 200.0]}", r"payload\.com_m\[2\] = 200 m is outside the allowed range \[-100, 100\] m"),
    ("payload: {mass_kg: 2.0e6, inertia_kg_m2: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]}", r"payload\.mass_kg = 2e\+06 kg is outside the allowed range \[0, 1e\+06\] kg"),
    ("upper_link: {mass_kg: 1.0e7}", r"upper_link\.mass_kg = 1e\+07 kg is outside the allowed range \(0, 1e\+06\] kg"),
    ("platform: {inertia_kg_m2: [1.0e10, 1.0e10, 1.0e10, 0.0, 0.0, 0.0]}", r"platform\.inertia_kg_m2\[0\] = 1e\+10 kg m\^2 is outside the allowed range \[-1e\+09, 1e\+09\]"),
    ("platform: {inertia_kg_m2: [1.0e308, 1.0e308, 1.0e308, 0.0, 0.0, 0.0]}", r"platform\.inertia_kg_m2\[0\] = 1e\+308 kg m\^2 is outside the allowed range"),
    ("layout: {base_pair_separation_deg: 120.0}", r"layout\.base_pair_separation_deg = 120 deg is outside the allowed range \(0, 120\) deg"),
    ("layout: {platform_pair_center_deg: 400.0}", r"layout\.platform_pair_center_deg = 400 deg is outside the allowed range \[-360, 360\] deg"),
    ("layout: {platform_joint_z_m: 200.0}", r"layout\.platform_joint_z_m = 200 m is outside the allowed range \[-100, 100\] m"),
    ("layout: {base_radius_m: 1000.0}", r"layout\.base_radius_m = 1000 m is outside the allowed range \(0, 100\] m"),
    ("home_height_m: 200.0", r"home_height_m = 200 m is outside the allowed range \(0, 100\] m"),
    ("legs: {force_limit_n: 1.0e10}", r"legs\.force_limit_n = 1e\+10 N is outside the allowed range \(0, 1e\+09\] N"),
    ("legs: {damping_n_s_per_m: 1.0e13}", r"legs\.damping_n_s_per_m = 1e\+13 N s/m is outside the allowed range \[0, 1e\+12\] N s/m"),
    ("legs: {stiffness_n_per_m: true}", r"wrong type: Expected a <class 'float'> value for 'stiffness_n_per_m'"),
    ("legs: {stiffness_n_per_m: 2.0e7}\nlegs: {damping_n_s_per_m: 1.0}", r"duplicate key 'legs' \(line 2\); each key may appear once per section"),
    ("home_height_m: 01", r"'01' \(line 1\) is a YAML 1\.1 octal number \(= 1\); write 1 if you mean that, or quote it"),
    ("home_height_m: 1:15", r"'1:15' \(line 1\) is a YAML 1\.1 base-60 number \(= 75\)"),
    ("platform: ~", r"'platform' is empty \(null\); it must be a mapping of mass_kg, inertia_kg_m2"),
    ("legs: 5", r"'legs' must be a mapping of stiffness_n_per_m, .*; got int 5"),
    ("controller: !NoSuchController {}", r"'controller': the tag !NoSuchController is not allowed here"),
    ("controller: !CascadeControllerConfig {pointing_bandwidth_fraction: 2.0}", r"controller\.pointing_bandwidth_fraction = 2 is outside the allowed range \(0, 1\]"),
    ("layout: " + "[" * 40 + "]" * 40, r"scenario YAML: nested deeper than 32 levels"),
    ("", r"scenario YAML: is empty; expected a YAML mapping of keys to values"),
    ("# only a comment\n", r"scenario YAML: is empty"),
    ("name: a\n---\nname: b\n", r"malformed YAML: expected a single document in the stream"),
    ("a: &x [*x]", r"scenario YAML: nested deeper than 32 levels"),
    ("base_scenario: 5", r"base_scenario must be a string; got 5|wrong type"),
]


@pytest.mark.parametrize("text,message", YAML_CASES, ids=[f"yaml{i}" for i in range(len(YAML_CASES))])
def test_bad_scenario_yaml(text, message):
    with pytest.raises(ScenarioError, match=message):
        scenario_from_yaml_string(text, defaults=load_scenario("paper_k1"))


CLI_CASES = [
    (["info", "--scenario", "/no/such/file.yaml"], r"'/no/such/file\.yaml' is neither a shipped scenario"),
    (["modal", "--roll-deg", "50"], r"roll, pitch, yaw\] = \[50\.0, 0\.0, 0\.0\] deg is outside the workspace: leg \d length .* outside the stroke \[1, 1\.6\] m"),
    (["modal", "--leg-stiffness", "-1"], r"--leg-stiffness = -1 is outside the allowed range \[1, 1e\+15\]"),
    (["modal", "--pitch-deg", "nan"], r"--pitch-deg = nan is outside the allowed range"),
    (["frf", "--direction", "w"], r"--direction: invalid choice: 'w'"),
    (["frf", "--direction", "x", "--damping-ratio", "1"], r"--damping-ratio = 1 is outside the allowed range \[0, 1\)"),
    (["frf", "--direction", "x", "--damping-ratio", "-0.01"], r"--damping-ratio = -0\.01 is outside the allowed range \[0, 1\)"),
    (["frf", "--direction", "x", "--f-min-hz", "50", "--f-max-hz", "10"], r"--f-min-hz 50 must be < --f-max-hz 10 \(the frequency range must be non-empty\)"),
    (["frf", "--direction", "x", "--f-min-hz", "-5"], r"--f-min-hz = -5 is outside the allowed range \[0, inf\]"),
    (["frf", "--direction", "z", "--amplitude-n", "0"], r"--amplitude-n = 0 is outside the allowed range"),
    (["forces", "--motion", "roll", "--amplitude-deg", "60"], r"roll swing pose .* is outside the workspace"),
    (["forces", "--motion", "pitch", "--load-kg", "-5"], r"--load-kg = -5 is outside the allowed range \[0, 1e\+06\]"),
    (["forces", "--motion", "pitch", "--period-s", "0"], r"--period-s = 0 is outside the allowed range \[0.01, 10000\]"),
    (["simulate", "--maneuver", "paper", "--duration", "-1", "--out", "{tmp}/sim"], r"--duration = -1 is outside the allowed range \(0, 3600\]"),
    (["simulate", "--maneuver", "loop", "--out", "{tmp}/sim"], r"--maneuver: invalid choice: 'loop'"),
    (["simulate", "--maneuver", "paper", "--out", "{tmp}/sim", "--model-scale", "0"], r"--model-scale = 0 is outside the allowed range \[0\.1, 10\]"),
    (["sweep", "--grid", "roll_deg=-20:20:0", "--out", "{tmp}/s.csv"], r"--grid roll_deg: COUNT = 0 must be >= 1"),
    (["sweep", "--grid", "colour=1:2:3", "--out", "{tmp}/s.csv"], r"--grid: unknown parameter 'colour' \(known parameters: x_offset_m"),
    (["sweep", "--grid", "roll_deg=20:-20", "--out", "{tmp}/s.csv"], r"expected NAME=START:STOP:COUNT"),
    (["calibrate", "--target-hz", "12,-3", "--param", "payload_mass_kg=1:2"], r"--target-hz 12,-3: every frequency must be a number in the allowed range \(0, 1e6\] Hz"),
    (["calibrate", "--target-hz", "12", "--param", "payload_mass_kg=5:1"], r"--param payload_mass_kg=5:1: bounds must satisfy 0 < LO < HI < inf"),
    (["calibrate", "--target-hz", "12", "--param", "paint_kg=1:5"], r"--param paint_kg=1:5: unknown parameter 'paint_kg'"),
    (["reproduce", "--only", "everything", "--out", "{tmp}/r"], r"--only everything: unknown study; allowed: kinematics"),
    # --- scenario files and --set, through the commands (every loader: size, text, depth, plausibility) ---
    (["info", "--scenario", "{tmp}/fifo.yaml"], r"scenario file .*fifo\.yaml: is not a regular file \(a FIFO, socket or device\)"),
    (["info", "--scenario", "{tmp}/folder"], r"scenario file .*folder: is a folder, not a YAML file"),
    (["info", "--scenario", "{tmp}/empty.yaml"], r"scenario file .*empty\.yaml: is empty; expected a YAML mapping"),
    (["info", "--scenario", "{tmp}/binary.yaml"], r"scenario file .*binary\.yaml: holds NUL bytes; it is a binary file, not YAML text"),
    (["info", "--scenario", "{tmp}/latin1.yaml"], r"scenario file .*latin1\.yaml: is not UTF-8 text \(byte 9: invalid continuation byte\)"),
    (["info", "--scenario", "{tmp}/big.yaml"], r"scenario file .*big\.yaml: 1000001 bytes is larger than the limit of 1000000 bytes"),
    (["info", "--scenario", "{tmp}/chain_0.yaml"], r"base_scenario: chain longer than 16 files at .*chain_16\.yaml"),
    (["info", "--scenario", "{tmp}/cycle_a.yaml"], r"base_scenario: cycle through .*cycle_a\.yaml"),
    (["info", "--scenario", "{tmp}/standalone.yaml"], r"missing required fields layout, home_height_m, .* \(a scenario without base_scenario must give every mechanism field"),
    (["info", "--scenario", "{tmp}/deep.yaml"], r"scenario file .*deep\.yaml: nested deeper than 32 levels \(line 1\)"),
    (["info", "--scenario", "{tmp}/dup.yaml"], r"scenario file .*dup\.yaml: duplicate key 'mass_kg' \(line 4\)"),
    (["info", "--set", "platform.mass_kg=1e-300"], r"platform\.mass_kg = 1e-300 kg is outside the allowed range \[1e-06, 1e\+06\] kg \(lighter than any real body\)"),
    (["info", "--set", "lower_link.mass_kg=1e-9"], r"lower_link\.mass_kg = 1e-09 kg is outside the allowed range \[1e-06, 1e\+06\] kg"),
    (["info", "--set", "payload.mass_kg=1e-9", "--set", "payload.inertia_kg_m2=[1e-9,1e-9,1e-9,0,0,0]"], r"payload\.mass_kg = 1e-09 kg is outside the allowed range \[1e-06"),
    (["info", "--set", "platform.inertia_kg_m2=[1e-300,1e-300,1e-300,0,0,0]"], r"platform\.inertia_kg_m2 = .*: smallest principal moment 1e-300 kg m\^2 is below 1e-13 kg m\^2"),
    (["info", "--set", "platform.mass_kg=1e-6", "--set", "platform.inertia_kg_m2=[1e6,1e6,1e6,0,0,0]"], r"radius of gyration sqrt\(I / m\) = 1e\+06 m is outside the allowed range \[0, 100\] m"),
    (["info", "--set", "legs.stiffness_n_per_m=1e-300"], r"legs\.stiffness_n_per_m = 1e-300 N/m is outside the allowed range \[1, 1e\+15\] N/m"),
    (["modal", "--set", "bushing.force_stiffness_n_per_m=1e-300"], r"bushing\.force_stiffness_n_per_m = 1e-300 N/m is softer than the legs it closes \(legs\.stiffness_n_per_m = 2e\+07 N/m\).* allowed range \[2e\+07, 1e\+15\] N/m"),
    (["info", "--set", "actuator.coulomb_friction_n=60000"], r"actuator\.coulomb_friction_n = 60000 N is not below the force limit legs\.force_limit_n = 60000 N .* allowed range \[0, 60000\) N"),
    (["info", "--set", "model.sdf_url={tmp}/fifo_model.sdf"], r"model\.sdf_url = '.*fifo_model\.sdf': is not a regular file"),
    (["info", "--set", "model.sdf_url=/etc/passwd"], r"model\.sdf_url = '/etc/passwd': not a model file; allowed: a package:// URL or a path ending in \.sdf, \.urdf, \.xml"),
    (["info", "--set", "model.sdf_url={tmp}/missing.sdf"], r"model\.sdf_url = '.*missing\.sdf': no such file"),
    (["info", "--set", "name="], r"name = '' must be a non-empty name \(1 to 200 printable characters\)"),
    (["export-sdf", "--out", "{tmp}/m.sdf", "--set", "name=a-->b"], r"name = 'a-->b' holds '--', which cannot appear in the XML comment of the generated model"),
    (["info", "--set", "name=" + "x" * 201], r"name is 201 characters long; allowed: 1 to 200 printable characters"),
    (["info", "--set", "base_scenario=paper_k2"], r"--set base_scenario=paper_k2: base_scenario cannot be overridden .* give the scenario with --scenario instead"),
    (["info", "--set", "gravity_m_s2=0"], r"--set gravity_m_s2=0: wrong type: a list was expected where a single value was given"),
    (["info", "--set", "legs.stiffness_n_per_m=017"], r"--set legs\.stiffness_n_per_m=017: VALUE: '017' \(line 1\) is a YAML 1\.1 octal number \(= 15\)"),
    (["info", "--set", "legs.stiffness_n_per_m=1:30"], r"is a YAML 1\.1 base-60 number \(= 90\)"),
    (["info", "--set", "legs.stiffnes_n_per_m=3e7"], r"unknown key 'legs\.stiffnes_n_per_m'; did you mean 'legs\.stiffness_n_per_m'\?"),
    (["info", "--set", "colour=red"], r"--set colour=red: unknown key 'colour' \(the top level accepts: name, "),
    (["info", "--set", "legs.stiffness_n_per_m=[1,"], r"--set legs\.stiffness_n_per_m=\[1,: VALUE: malformed YAML"),
    (["info", "--set", "legs.stiffness_n_per_m=&a [*a]"], r"--set legs\.stiffness_n_per_m=&a \[\*a\]: VALUE: nested deeper than 32 levels"),
    (["info", "--set", "legs.stiffness_n_per_m"], r"--set legs\.stiffness_n_per_m: expected KEY=VALUE with a dotted KEY"),
    (["info", "--set", "=3"], r"--set =3: KEY must be a dotted path of field names"),
    (["info", "--set", "platform=~"], r"'platform' is empty \(null\); it must be a mapping of mass_kg, inertia_kg_m2"),
    (["info", "--set", "legs.stiffness_n_per_m=1e400"], r"legs\.stiffness_n_per_m = inf must be a finite number in the allowed range \(0, 1e\+15\] N/m"),
    (["info", "--set", "controller=!Nope {}"], r"'controller': the tag !Nope is not allowed here \(allowed: WorkspaceControllerConfig, CascadeControllerConfig"),
    (["info", "--bogus"], r"antenna-drake: error: unrecognized arguments: --bogus"),
    (["nocommand"], r"argument COMMAND: invalid choice: 'nocommand'"),
    # --- modal ---
    (["modal", "--roll-deg", "90"], r"--roll-deg = 90 is outside the allowed range \(-90, 90\)"),
    (["modal", "--roll-deg", "inf"], r"--roll-deg = inf is outside the allowed range"),
    (["modal", "--pitch-deg", "abc"], r"--pitch-deg must be a number; got 'abc'"),
    (["modal", "--leg-stiffness", "1e16"], r"--leg-stiffness = 1e16 is outside the allowed range \[1, 1e\+15\]"),
    (["modal", "--leg-stiffness", "0.5"], r"--leg-stiffness = 0\.5 is outside the allowed range \[1, 1e\+15\]"),
    (["modal", "--method", "fem"], r"argument --method: invalid choice: 'fem' \(choose from 'linearize', 'rigid_loop'\)"),
    (["modal", "--out", "{tmp}/modes.txt"], r"--out .*modes\.txt: unknown extension '\.txt'; allowed: \.csv"),
    (["modal", "--out", "{tmp}/fifo.csv", "--force"], r"--out .*fifo\.csv: exists and is not a regular file \(never replaced, even with --force\)"),
    (["modal", "--out", "{tmp}/dir.csv"], r"--out .*dir\.csv: is a folder; give a file name"),
    (["modal", "--out", "{tmp}/link.csv", "--force"], r"--out .*link\.csv: exists and is not a regular file"),
    (["modal", "--out", "{tmp}/foreign.csv"], r"--out .*foreign\.csv: file exists; pass --force to replace it"),
    (["modal", "--out", "{tmp}/foreign.csv", "--force"], r"--out .*foreign\.csv: exists and was not written by this command \(it does not start with 'mode,frequency_hz,damping_ratio,label'\)"),
    (["modal", "--out", "{tmp}/plain/modes.csv"], r"--out .*plain/modes\.csv: cannot create a file under .*plain \(not a writable folder\)"),
    (["modal", "--out", ""], r"--out: must name a file \(got an empty string\)"),
    # --- frf ---
    (["frf", "--direction", "x", "--num-frequencies", "1"], r"--num-frequencies = 1 is outside the allowed range \[2, 100000\]"),
    (["frf", "--direction", "x", "--num-frequencies", "1e6"], r"--num-frequencies = 1e6 is outside the allowed range \[2, 100000\]"),
    (["frf", "--direction", "x", "--num-frequencies", "2.5"], r"--num-frequencies must be a whole number; got '2\.5'"),
    (["frf", "--direction", "x", "--f-max-hz", "0"], r"--f-max-hz = 0 is outside the allowed range \(0, 1e\+06\]"),
    (["frf", "--direction", "x", "--f-max-hz", "2e6"], r"--f-max-hz = 2e6 is outside the allowed range \(0, 1e\+06\]"),
    (["frf", "--direction", "x", "--f-min-hz", "2e6", "--f-max-hz", "1e6"], r"--f-min-hz 2e\+06 must be < --f-max-hz 1e\+06 \(the frequency range must be non-empty\)"),
    (["frf", "--direction", "x", "--amplitude-n", "-1"], r"--amplitude-n = -1 is outside the allowed range \(0, 1e\+09\]"),
    (["frf", "--direction", "x", "--amplitude-n", "1e10"], r"--amplitude-n = 1e10 is outside the allowed range \(0, 1e\+09\]"),
    (["frf", "--direction", "X"], r"argument --direction: invalid choice: 'X'"),
    (["frf"], r"the following arguments are required: --direction"),
    (["frf", "--direction", "x", "--f-min-hz", "500", "--method", "rigid_loop"], r"--f-min-hz 500 must be < the default --f-max-hz \d+ \(twice the highest mechanism mode\); give --f-max-hz"),
    (["frf", "--direction", "x", "--out", "{tmp}/foreign.csv", "--force"], r"--out .*foreign\.csv: exists and was not written by this command \(it does not start with 'frequency_hz,amplitude_'\)"),
    # --- loop ---
    (["loop", "--num-frequencies", "1"], r"--num-frequencies = 1 is outside the allowed range \[2, 5000\]"),
    (["loop", "--num-frequencies", "5001"], r"--num-frequencies = 5001 is outside the allowed range \[2, 5000\]"),
    (["loop", "--num-frequencies", "x"], r"--num-frequencies must be a whole number in \[2, 5000\]; got 'x'"),
    (["loop", "--model-scale", "0"], r"--model-scale = 0 is outside the allowed range \[0\.1, 10\]"),
    (["loop", "--controller", "nosuch"], r"argument --controller: invalid choice: 'nosuch'"),
    (["loop", "--wind-direction-deg", "400"], r"--wind-direction-deg = 400 is outside the allowed range \[-360, 360\]"),
    (["loop", "--out", "{tmp}/bode.txt"], r"--out .*bode\.txt: unknown extension '\.txt'; allowed: \.csv"),
    (["loop", "--out", "{tmp}/foreign.csv", "--force"], r"--out .*foreign\.csv: exists and was not written by this command \(it does not start with '# antenna-drake loop '\)"),
    (["loop", "--out", "{tmp}/fifo.csv"], r"--out .*fifo\.csv: exists and is not a regular file"),
    # --- export-sdf ---
    (["export-sdf"], r"the following arguments are required: --out"),
    (["export-sdf", "--out", "{tmp}/fifo.sdf", "--force"], r"--out .*fifo\.sdf: exists and is not a regular file"),
    (["export-sdf", "--out", "{tmp}/folder", "--force"], r"--out .*folder: is a folder; give a file name"),
    (["export-sdf", "--out", "{tmp}/foreign.sdf", "--force"], r"--out .*foreign\.sdf: exists and was not written by this command \(it does not start with '<\?xml version=\"1\.0\"\?>"),
    (["export-sdf", "--out", "/dev/null", "--force"], r"--out /dev/null: exists and is not a regular file"),
    (["export-sdf", "--out", ""], r"--out: must name a file \(got an empty string\)"),
    # --- simulate: --out ---
    (["simulate", "--out", ""], r"--out: must name a folder \(got an empty string\)"),
    (["simulate", "--out", "{tmp}/fifo"], r"--out .*fifo: exists and is not a folder \(a file, FIFO, socket or device is never replaced, even with --force\)"),
    (["simulate", "--out", "{tmp}/link", "--force"], r"--out .*link: is a symbolic link; antenna-drake writes only real folders"),
    (["simulate", "--out", "{tmp}/foreign_run", "--force"], r"--out .*foreign_run: was not written by antenna-drake \(it has no \.antenna-drake-output\.json marker of its own"),
    (["simulate", "--out", "{tmp}/foreign_run"], r"--out .*foreign_run: folder is not empty; choose another folder or pass --force to overwrite"),
    (["simulate", "--out", "{tmp}/plain/run"], r"--out .*plain/run: .*plain is not a folder"),
    (["simulate", "--out", "/"], r"--out /: is the root folder; give a folder below it"),
    (["simulate", "--out", "/dev/null", "--force"], r"--out /dev/null: exists and is not a folder"),
    # --- simulate: options and combinations ---
    (["simulate", "--out", "{tmp}/sim", "--law", "pd_legs", "--controller", "cascade"], r"--controller cascade and --law pd_legs name different controllers; give one"),
    (["simulate", "--out", "{tmp}/sim", "--maneuver", "hold", "--set", "custom_maneuver.move_duration_s=2"], r"--maneuver hold and --set custom_maneuver\.move_duration_s=2 both choose the maneuver; give one"),
    (["simulate", "--out", "{tmp}/sim", "--set", "duration_s=1e-9"], r"duration_s = 1e-09 s is shorter than one log period \(log_period_s = 0\.001 s\); allowed range \[0\.001, 3600\] s"),
    (["simulate", "--out", "{tmp}/sim", "--duration", "3600", "--set", "log_period_s=1e-5"], r"log_period_s = 1e-05 s over duration_s = 3600 s gives 3\.6e\+08 log samples, more than the 4e\+06 kept in memory; allowed: log_period_s >= 0\.0009 s"),
    (["simulate", "--out", "{tmp}/sim", "--seed", "9223372036854775808"], r"--seed = 9223372036854775808 is outside the allowed range \[0, 2\^63\)"),
    (["simulate", "--out", "{tmp}/sim", "--seed", "1.5"], r"--seed must be a whole number in \[0, 2\^63\); got '1\.5'"),
    (["simulate", "--out", "{tmp}/sim", "--sensor-seed", "-1"], r"--sensor-seed = -1 is outside the allowed range \[0, 2\^63\)"),
    (["simulate", "--out", "{tmp}/sim", "--wind-speed-m-s", "61"], r"--wind-speed-m-s = 61 is outside the allowed range \[0, 60\]"),
    (["simulate", "--out", "{tmp}/sim", "--wind-direction-deg", "361"], r"--wind-direction-deg = 361 is outside the allowed range \[-360, 360\]"),
    (["simulate", "--out", "{tmp}/sim", "--turbulence-intensity", "1.5"], r"--turbulence-intensity = 1\.5 is outside the allowed range \[0, 1\]"),
    (["simulate", "--out", "{tmp}/sim", "--bushing-stiffness", "1e5"], r"--bushing-stiffness = 1e5 is outside the allowed range \[1e\+06, 1e\+13\]"),
    (["simulate", "--out", "{tmp}/sim", "--max-bushing-deflection-m", "2"], r"--max-bushing-deflection-m = 2 is outside the allowed range \[1e-12, 1\]"),
    (["simulate", "--out", "{tmp}/sim", "--fk-tolerance-m", "0"], r"--fk-tolerance-m = 0 is outside the allowed range \[1e-15, 1\]"),
    (["simulate", "--out", "{tmp}/sim", "--duration", "3601"], r"--duration = 3601 is outside the allowed range \(0, 3600\]"),
    (["simulate", "--out", "{tmp}/sim", "--controller", "nosuch"], r"argument --controller: invalid choice: 'nosuch'"),
    (["simulate", "--out", "{tmp}/sim", "--leg-model", "rigid"], r"argument --leg-model: invalid choice: 'rigid'"),
    (["simulate", "--out", "{tmp}/sim", "--exact-state"], r"exact_state_feedback applies to leg_model ideal_force only"),
    (["simulate", "--out", "{tmp}/sim", "--set", "base_scenario=paper_k2"], r"--set base_scenario=paper_k2: base_scenario cannot be overridden"),
    (["simulate", "--out", "{tmp}/sim", "--set", "controller.nosuch=1"], r"unknown key 'controller.nosuch' \(section 'controller' accepts: control_period_s, "),
    (["simulate", "--out", "{tmp}/sim", "--set", "platform.mass_kg=1e-300"], r"platform\.mass_kg = 1e-300 kg is outside the allowed range \[1e-06, 1e\+06\] kg"),
    (["simulate", "--out", "{tmp}/sim", "--set", "wind.mean_speed_m_s=100"], r"wind\.mean_speed_m_s = 100 m/s is outside the allowed range \[0, 60\] m/s"),
    # --- simulate --config: run files ---
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_dup.yaml"], r"run file .*run_dup\.yaml: duplicate key 'maneuver' \(line 2\)"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/empty.yaml"], r"run file .*empty\.yaml: is empty; expected a YAML mapping"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/binary.yaml"], r"run file .*binary\.yaml: holds NUL bytes"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/folder"], r"run file .*folder: is a folder, not a YAML file"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/fifo.yaml"], r"run file .*fifo\.yaml: is not a regular file"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/missing.yaml"], r"run file .*missing\.yaml: no such file"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_unknown.yaml"], r"unknown key 'manoeuvre'; did you mean 'maneuver'\?"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_maneuver.yaml"], r"maneuver = 'nosuch' is not allowed .*\(allowed: paper, pitch20"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_tiny.yaml"], r"custom_maneuver\.move_duration_s = 1e-300 s is outside the allowed range \[0\.001, 3600\] s"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_wind.yaml"], r"wind\.mean_speed_m_s = 1e\+300 m/s is outside the allowed range \[0, 60\] m/s"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_sensors.yaml"], r"'sensors' is empty \(null\); it must be a mapping of encoders, load_cells, imu, noise, seed"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_seed.yaml"], r"sensors\.seed = -1 is outside the allowed range \[0, 9223372036854775807\]"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_scheme.yaml"], r"simulator_config\.integration_scheme = 'rk45' is not allowed .*\(allowed: bogacki_shampine3, "),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_step.yaml"], r"simulator_config\.max_step_size = 1 s is outside the allowed range \[1e-07, 0\.1\] s"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_start.yaml"], r"simulator_config\.start_time = 1\.0 must be 0 \(runs start at rest\)"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_logp.yaml"], r"duration_s = 0\.05 s is shorter than one log period \(log_period_s = 0\.5 s\)"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_memory.yaml"], r"log_period_s = 1e-05 s over duration_s = 3600 s gives 3\.6e\+08 log samples"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_ctrl_tag.yaml"], r"'controller': the tag !Nope is not allowed here"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_ctrl_value.yaml"], r"controller\.pointing_bandwidth_fraction = 1e\+300 is outside the allowed range \(0, 1\]"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_overrides.yaml"], r"--set legs\.stiffness_n_per_m: expected KEY=VALUE with a dotted KEY"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_scenario.yaml"], r"'no_such_scenario\.yaml' is neither a shipped scenario"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_scale.yaml"], r"model_scale = 20 is outside the allowed range \[0\.1, 10\]"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_damping.yaml"], r"structural_damping_ratio = 0\.9 is outside the allowed range \[0, 0\.5\]"),
    (["simulate", "--out", "{tmp}/sim", "--config", "{tmp}/run_octal.yaml"], r"run file .*run_octal\.yaml: '010' \(line 1\) is a YAML 1\.1 octal number \(= 8\)"),
    # --- reproduce: --out ---
    (["reproduce", "--only", "kinematics", "--out", "{tmp}/foreign_run", "--force"], r"--out .*foreign_run: was not written by antenna-drake"),
    (["reproduce", "--only", "kinematics", "--out", "{tmp}/fifo"], r"--out .*fifo: exists and is not a folder"),
    (["reproduce", "--only", "kinematics", "--out", "{tmp}/link", "--force"], r"--out .*link: is a symbolic link"),
]

#: Files the command-line cases refer to as {tmp}/NAME (None: a FIFO; a dict: a folder of files).
FIXTURES = {
    "fifo.yaml": None, "fifo.csv": None, "fifo.sdf": None, "fifo": None, "fifo_model.sdf": None,
    "folder": {"keep.txt": "keep"}, "dir.csv": {}, "foreign_run": {"thesis.tex": "precious"},
    "foreign.csv": "a user's table\n", "foreign.sdf": "<sdf/>\n", "plain": "a file, not a folder\n",
    "empty.yaml": "", "binary.yaml": "name: x\n\x00\n", "latin1.yaml": b"name: caf\xe9 paper\n",
    "big.yaml": "#" * 1_000_001, "deep.yaml": "a: " + "[" * 100 + "]" * 100 + "\n",
    "dup.yaml": "base_scenario: paper_k1\nplatform:\n  mass_kg: 60.0\n  mass_kg: 61.0\n",
    "standalone.yaml": "name: strut\nplatform: {mass_kg: 0.1, inertia_kg_m2: [1e-4, 1e-4, 1e-4, 0, 0, 0]}\n",
    "cycle_a.yaml": "base_scenario: cycle_b.yaml\n", "cycle_b.yaml": "base_scenario: cycle_a.yaml\n",
    **{f"chain_{i}.yaml": f"base_scenario: chain_{i + 1}.yaml\n" for i in range(20)},
    "chain_20.yaml": "base_scenario: paper_k1\n",
    "run_dup.yaml": "maneuver: paper\nmaneuver: hold\n", "run_unknown.yaml": "manoeuvre: paper\n",
    "run_maneuver.yaml": "maneuver: nosuch\n", "run_tiny.yaml": "custom_maneuver: {move_duration_s: 1.0e-300}\n",
    "run_wind.yaml": "wind: {mean_speed_m_s: 1.0e+300}\n", "run_sensors.yaml": "sensors: ~\n",
    "run_seed.yaml": "sensors: {seed: -1}\n", "run_scheme.yaml": "simulator_config: {integration_scheme: rk45}\n",
    "run_step.yaml": "simulator_config: {max_step_size: 1.0}\n", "run_start.yaml": "simulator_config: {start_time: 1.0}\n",
    "run_logp.yaml": "log_period_s: 0.5\nduration_s: 0.05\n", "run_memory.yaml": "duration_s: 3600\nlog_period_s: 1.0e-5\n",
    "run_ctrl_tag.yaml": "controller: !Nope {}\n",
    "run_ctrl_value.yaml": "controller: !CascadeControllerConfig {pointing_bandwidth_fraction: 1.0e+300}\n",
    "run_overrides.yaml": "scenario_overrides: ['legs.stiffness_n_per_m']\n",
    "run_scenario.yaml": "scenario: no_such_scenario.yaml\n", "run_scale.yaml": "model_scale: 20\n",
    "run_damping.yaml": "structural_damping_ratio: 0.9\n", "run_octal.yaml": "log_period_s: 010\n",
}


def _make_fixtures(root):
    import os

    for name, content in FIXTURES.items():
        p = root / name
        if content is None:
            os.mkfifo(p)
        elif isinstance(content, dict):
            p.mkdir()
            for sub, text in content.items():
                (p / sub).write_text(text)
        else:
            p.write_bytes(content if isinstance(content, bytes) else content.encode())
    os.symlink(root / "foreign.csv", root / "link.csv")
    os.symlink(root / "foreign_run", root / "link")


def _tree(root):
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() and not p.is_symlink() else None)
            for p in sorted(root.rglob("*")) if not p.is_fifo()}


@pytest.mark.parametrize("argv,message", CLI_CASES, ids=[f"cli{i}-{c[0][0]}" for i, c in enumerate(CLI_CASES)])
def test_bad_command_line(argv, message, tmp_path, capsys):
    """Exit 2, nothing on stdout, ONE line on stderr that matches, and nothing written anywhere."""
    import re

    _make_fixtures(tmp_path)
    before = _tree(tmp_path)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    try:
        code = main(argv)
    except SystemExit as e:  # argparse usage errors
        code = e.code
    captured = capsys.readouterr()
    assert code == 2, captured.err
    assert captured.out == ""
    assert "Traceback" not in captured.err and captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith("antenna-drake") and "error:" in captured.err
    assert re.search(message, captured.err), captured.err
    assert _tree(tmp_path) == before


def _soft_bushing():
    from antenna_drake.analysis.modal import modal_analysis

    s = load_scenario("paper_k1")
    # stiffer than the legs (the plausibility rule) but too soft for the closure-separation rule
    s = dataclasses.replace(s, bushing=dataclasses.replace(s.bushing, force_stiffness_n_per_m=3e7),
                            model=dataclasses.replace(s.model, sdf_url=""))
    modal_analysis(s, s.home_pose, method="linearize")


def _near_singular_pose():
    """Roll 20 deg raises cond(J) above home's; with a limit of 3 the pose counts as near-singular."""
    from antenna_drake import kinematics as kin

    g = dataclasses.replace(load_scenario("paper_k1").geometry(), max_jacobian_condition=3.0)
    kin.require_in_workspace(g, kin.pose_from_rpy_deg(20, 0, 0, g.home_pose))


def _independent_condition_roll20() -> str:
    """cond of the dimensionless Jacobian from finite differences of leg lengths (not kinematics.jacobian)."""
    from scipy.spatial.transform import Rotation

    from antenna_drake import kinematics as kin

    g = load_scenario("paper_k1").geometry()
    X = kin.pose_from_rpy_deg(20, 0, 0, g.home_pose)
    R0 = Rotation.from_euler("xyz", X[3:]).as_matrix()  # Rz Ry Rx, Eq. 22

    def lengths(dp, dtheta):
        R = Rotation.from_rotvec(dtheta).as_matrix() @ R0
        return np.linalg.norm(X[:3] + dp + g.p_PB @ R.T - g.p_WA, axis=1)

    h, r = 1e-7, np.mean(np.linalg.norm(g.p_PB[:, :2], axis=1))
    J = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        J[:, j] = (lengths(e[:3], e[3:]) - lengths(-e[:3], -e[3:])) / (2 * h)
    sv = np.linalg.svd(J * np.r_[1, 1, 1, [1 / r] * 3], compute_uv=False)
    return f"{sv[0] / sv[-1]:.4g}".replace(".", r"\.")


def _open_loop_times(t):
    from antenna_drake.drake_dynamics import simulate_open_loop

    s = load_scenario("paper_k1")
    simulate_open_loop(s, np.asarray(t, float), np.zeros((len(t), 6)), np.tile(s.home_pose, (len(t), 1)),
                       np.zeros(6), np.zeros(6))


def _calibrate_empty():
    from antenna_drake.calibration import calibrate

    calibrate(load_scenario("paper_k1"), [], {"payload_mass_kg": (1.0, 2.0)})


def _frf_bad_range():
    from antenna_drake.analysis.frf import harmonic_response
    from antenna_drake.analysis.modal import modal_analysis

    s = load_scenario("paper_k1")
    harmonic_response(modal_analysis(s, s.home_pose, method="rigid_loop"), f_min_hz=-1.0)


def _check_run(**fields):
    from antenna_drake.config.plausibility import check_run
    from antenna_drake.config.run import RunConfig

    check_run(RunConfig(**fields), move_duration_s=2.0)


def _parse(text):
    from antenna_drake.config.yaml_io import parse_mapping

    parse_mapping(text, "test.yaml")


API_CASES = [
    (lambda: _check_run(log_period_s=0.5, duration_s=0.1), r"duration_s = 0\.1 s is shorter than one log period"),
    (lambda: _check_run(log_period_s=2.5), r"the maneuver's move_duration_s = 2 s is shorter than one log period"),
    (lambda: _check_run(log_period_s=1e-5, duration_s=3000.0), r"gives 3e\+08 log samples, more than the 4e\+06"),
    (lambda: _parse("base: &b {x: 1}\nc:\n  <<: *b\n  y: 2\n  y: 3\n"), r"test\.yaml: duplicate key 'y' \(line 5\)"),
    (lambda: _parse("a: 0777\n"), r"test\.yaml: '0777' \(line 1\) is a YAML 1\.1 octal number \(= 511\)"),
    (lambda: __import__("antenna_drake.outputs.folders").outputs.folders.check_output_dir("", force=True), r"--out: must name a folder"),
    (_soft_bushing, r"bushing\.force_stiffness_n_per_m = 3e\+07 N/m is too soft: the lowest closure mode .* at least 20 is required"),
    (_near_singular_pose, "Jacobian condition number " + _independent_condition_roll20()
     + r" exceeds the limit 3 \(near-singular pose\)"),
    (lambda: _open_loop_times([]), r"t_s must hold at least 2 sample times"),
    (lambda: _open_loop_times([0.0, 0.2, 0.1]), r"t_s must be strictly increasing \(sample 2: 0\.1 s after 0\.2 s\)"),
    (_calibrate_empty, r"target_hz = \[\] must be a non-empty list of finite frequencies > 0 Hz"),
    (_frf_bad_range, r"f_min_hz"),
    (lambda: load_scenario("paper_k1").geometry() and __import__("antenna_drake.kinematics").kinematics.forward_kinematics(
        load_scenario("paper_k1").geometry(), [5.0, 0.1, 5.0, 5.0, 5.0, 5.0]), r"forward kinematics did not converge to 1e-10 m"),
]


@pytest.mark.parametrize("call,message", API_CASES, ids=[f"api{i}" for i in range(len(API_CASES))])
def test_bad_api_input(call, message):
    with pytest.raises(Exception, match=message):
        call()


def test_corpus_size():
    """The whole bad-input corpus (this file and tests/test_bad_inputs_files.py) holds at least 250 cases."""
    import test_bad_inputs_files as files

    assert len(YAML_CASES) + len(CLI_CASES) + len(API_CASES) + len(files.CASES) + len(files.API_CASES) >= 250


@pytest.mark.slow
def test_calibrate_cli_reports_a_bad_fit_with_status_3(tmp_path, capsys):
    """Matching one member of the lateral pair to a higher target cannot fit: exit 3, no --out file."""
    out = tmp_path / "cal.yaml"
    code = main(["calibrate", "--target-hz", "12.4,22.5,31.4", "--param", "payload_mass_kg=100:20000",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 3 and "the fit misses the targets by up to" in err and not out.exists()


def test_calibrate_cli_names_an_invalid_start(capsys):
    code = main(["calibrate", "--target-hz", "12.4", "--param", "payload_mass_kg=100:20000",
                 "--param", "payload_izz_kg_m2=1:1000"])
    err = capsys.readouterr().err
    assert code == 2 and "payload.inertia_kg_m2" in err and "fit the missing components too" in err
