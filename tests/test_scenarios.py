"""Scenario files: schema errors name the field and the file; families build and are seeded."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from envs.disturbances import registered
from envs.disturbances.sensor_fault import KINDS
from envs.scenarios import Scenario, build_disturbance, load_suite
from estimation.config import ConfigError

SCENARIOS_DIR = Path(__file__).resolve().parents[1] / "configs" / "scenarios"
VALIDATION = "validation.yaml"  # model selection only: not in suite.yaml, seeds of its own
FAULTS = "faults.yaml"  # the sensor faults: a suite of their own (envs/disturbances/)
FAMILIES = [family.name for family in registered()]
LEVELLED_FAMILIES = (
    "tilted_tiles",
    "stepped_tiles",
    "heightfield",
    "push",
    "mass_errors",
    "drive_errors",
    "landing_errors",
)
FLOOR_XML = """
<mujoco>
  <option timestep="0.001"/>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1"/>
    <body name="torso" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.1 0.15 0.2" mass="10"/>
    </body>
  </worldbody>
</mujoco>
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_shipped_file_loads_and_suite_lists_them_all() -> None:
    """suite.yaml holds every disturbance of the paper's list; the sensor faults are a
    suite of their own (faults.yaml, issue 24), off the paper's list and its levels."""
    suite = load_suite(SCENARIOS_DIR / "suite.yaml")
    names = [s.name for s in suite.scenarios]
    for path in SCENARIOS_DIR.glob("*.yaml"):
        if path.name in ("suite.yaml", VALIDATION, FAULTS):
            continue
        for scenario in load_suite(path).scenarios:
            assert scenario.name in names, f"{path.name}: {scenario.name} missing from suite.yaml"
    assert suite.scenario("flat").families == []
    used = {f.family for s in suite.scenarios for f in s.families}
    assert used == set(FAMILIES) - {"sensor_fault"}
    faults = load_suite(SCENARIOS_DIR / FAULTS).scenarios
    assert {f.family for s in faults for f in s.families} == {"sensor_fault"}
    assert {(f.sensor, f.kind) for s in faults for f in s.families} == {
        (sensor, kind) for sensor, kinds in KINDS.items() for kind in kinds
    }
    for family in LEVELLED_FAMILIES:
        levels = {s.level for s in suite.scenarios if s.name.startswith(family)}
        assert levels == {"mild", "hard", "severe"}, family
    combined = [s for s in suite.scenarios if len({f.family for f in s.families}) >= 3]
    assert any(s.level == "severe" for s in combined)


def test_severe_suite_is_the_severe_levels_of_the_full_suite() -> None:
    full = load_suite(SCENARIOS_DIR / "suite.yaml").scenarios
    severe = load_suite(SCENARIOS_DIR / "severe.yaml").scenarios
    assert severe == [s for s in full if s.level in ("nominal", "severe")]
    assert {s.level for s in severe} == {"nominal", "severe"}
    assert len(severe) == 1 + len(LEVELLED_FAMILIES) + 1  # flat, each family, combined


def test_validation_seeds_are_disjoint_from_every_other_scenario_file() -> None:
    validation = load_suite(SCENARIOS_DIR / VALIDATION).scenarios
    held_out = {seed for s in validation for seed in s.seeds}
    for path in SCENARIOS_DIR.glob("*.yaml"):
        if path.name == VALIDATION:
            continue
        for scenario in load_suite(path).scenarios:
            assert not held_out & set(scenario.seeds), f"{path.name}: {scenario.name}"
    for family in LEVELLED_FAMILIES:
        levels = {s.level for s in validation if s.name.startswith(f"val_{family}")}
        assert levels == {"mild", "hard", "severe"}, family
    assert {f.family for s in validation for f in s.families} == set(FAMILIES) - {"sensor_fault"}


def test_levels_filter_keeps_those_levels_of_included_and_own_scenarios(tmp_path: Path) -> None:
    write(
        tmp_path,
        "a.yaml",
        "name: a\nscenarios:\n  - name: a_mild\n    level: mild\n"
        "  - name: a_severe\n    level: severe\n",
    )
    write(
        tmp_path,
        "b.yaml",
        "name: b\ninclude: [a.yaml]\nlevels: [nominal, severe]\nscenarios:\n"
        "  - name: b_flat\n    level: nominal\n  - name: b_hard\n    level: hard\n",
    )
    assert [s.name for s in load_suite(tmp_path / "b.yaml").scenarios] == ["a_severe", "b_flat"]
    write(tmp_path, "c.yaml", "name: c\ninclude: [b.yaml]\n")  # an include keeps its filter
    assert [s.name for s in load_suite(tmp_path / "c.yaml").scenarios] == ["a_severe", "b_flat"]
    write(tmp_path, "d.yaml", "name: d\ninclude: [a.yaml]\nlevels: [extreme]\n")
    with pytest.raises(ConfigError, match=r"levels.*extreme"):
        load_suite(tmp_path / "d.yaml")


@pytest.mark.parametrize(
    "body, field",
    [
        ("      - family: lava\n", "families.0"),  # unknown family
        ("      - family: tiles\n        max_tilt_deg: -2\n", "max_tilt_deg"),  # negative
        ("      - family: push\n        force_n: 10\n        duration: 0.1\n", "duration"),  # typo
        ("      - family: push\n        force_n: 10\n", "duration_s"),  # missing
        (
            "      - family: heightfield\n        amplitude_m: 0.01\n"
            "      - family: tiles\n        max_step_m: 0.01\n",
            "terrain",
        ),  # two terrains
    ],
    ids=["unknown_family", "negative", "typo", "missing", "two_terrains"],
)
def test_bad_file_names_the_field_and_the_file(tmp_path: Path, body: str, field: str) -> None:
    path = write(tmp_path, "bad.yaml", "name: bad\nscenarios:\n  - name: s\n    families:\n" + body)
    with pytest.raises(ConfigError) as error:
        load_suite(path)
    message = str(error.value)
    assert field in message and str(path) in message


def test_bad_included_file_is_named(tmp_path: Path) -> None:
    write(tmp_path, "inner.yaml", "name: inner\nscenarios:\n  - name: s\n    episodez: 3\n")
    outer = write(tmp_path, "outer.yaml", "name: outer\ninclude: [inner.yaml]\n")
    with pytest.raises(ConfigError, match=r"inner\.yaml.*episodez"):
        load_suite(outer)
    write(tmp_path, "gone.yaml", "name: gone\ninclude: [missing.yaml]\n")
    with pytest.raises(ConfigError, match=r"missing\.yaml"):
        load_suite(tmp_path / "gone.yaml")


def test_includes_merge_in_order_and_reject_cycles_and_repeats(tmp_path: Path) -> None:
    write(tmp_path, "a.yaml", "name: a\nscenarios:\n  - name: one\n")
    write(tmp_path, "b.yaml", "name: b\ninclude: [a.yaml]\nscenarios:\n  - name: two\n")
    assert [s.name for s in load_suite(tmp_path / "b.yaml").scenarios] == ["one", "two"]
    write(tmp_path, "c.yaml", "name: c\ninclude: [a.yaml, a.yaml]\n")
    with pytest.raises(ConfigError, match="repeated"):
        load_suite(tmp_path / "c.yaml")
    write(tmp_path, "d.yaml", "name: d\ninclude: [e.yaml]\n")
    write(tmp_path, "e.yaml", "name: e\ninclude: [d.yaml]\n")
    with pytest.raises(ConfigError, match="cycle"):
        load_suite(tmp_path / "d.yaml")


def test_seeds_follow_first_seed() -> None:
    scenario = Scenario.from_mapping({"name": "x", "episodes": 3, "first_seed": 10})
    assert scenario.seeds == [10, 11, 12]


ALL_FAMILIES = Scenario.from_mapping(
    {
        "name": "everything",
        "families": [
            {"family": "tiles", "max_tilt_deg": 3.0, "max_step_m": 0.01, "length_m": 1.0},
            {"family": "push", "force_n": 30.0, "duration_s": 0.1, "start_window_s": [0.0, 0.3]},
            {"family": "mass_errors", "added_mass_kg": 1.0, "com_offset_m": 0.01},
            {"family": "drive_errors", "servo_lag_s": 0.01, "spread_fraction": 0.2},
            {"family": "landing_errors", "position_m": 0.01},
        ],
    }
)


def episode(seed: int) -> tuple[str, np.ndarray, dict[str, float]]:
    """Run every hook of a composite on a small model; return what the seed decided."""
    rng = np.random.default_rng(seed)
    disturbance = build_disturbance(ALL_FAMILIES, rng)
    overrides = disturbance.robot_overrides()
    spec = mujoco.MjSpec.from_string(FLOOR_XML)
    disturbance.apply_to_spec(spec, rng)
    model = spec.compile()
    data = mujoco.MjData(model)
    disturbance.reset(model, data, rng)
    forces = []
    for i in range(40):
        disturbance.before_substeps(data, 0.01 * i)
        forces.append(data.xfrc_applied[1, :3].copy())
    truth = np.concatenate(
        [model.geom_pos.ravel(), model.body_mass, model.body_ipos.ravel(), np.ravel(forces)]
    )
    return disturbance.describe(), truth, overrides


def test_composite_is_seeded_family_by_family() -> None:
    text, truth, overrides = episode(7)
    again = episode(7)
    assert text == again[0] and overrides == again[2]
    np.testing.assert_array_equal(truth, again[1])
    other = episode(8)
    assert not np.array_equal(truth, other[1]) and overrides != other[2]
    for word in ("tiles", "push", "mass errors", "drive errors", "landing errors"):
        assert word in text


def test_nominal_scenario_changes_nothing() -> None:
    disturbance = build_disturbance(Scenario(name="flat"), np.random.default_rng(0))
    spec = mujoco.MjSpec.from_string(FLOOR_XML)
    disturbance.apply_to_spec(spec, np.random.default_rng(0))
    model = spec.compile()
    reference = mujoco.MjModel.from_xml_string(FLOOR_XML)
    assert model.ngeom == reference.ngeom
    assert disturbance.robot_overrides() == {}
    assert disturbance.ground_height(1.0, 0.0) == 0.0
    assert "nominal" in disturbance.describe()


@pytest.mark.slow
def test_scenario_episodes_are_seeded_on_the_robot() -> None:
    episode = pytest.importorskip("envs.episode")
    from envs.gait import GaitConfig

    suite = load_suite(SCENARIOS_DIR / "suite.yaml")
    run = episode.RunConfig(gait=GaitConfig(n_steps=4))
    for name in ("tilted_tiles_hard", "push_hard", "landing_errors_hard", "mass_errors_hard"):
        scenario = suite.scenario(name)
        first = episode.run_episode(run, "open-loop", 0, scenario)
        again = episode.run_episode(run, "open-loop", 0, scenario)
        assert (first.fell, first.steps_on_plan, first.description) == (
            again.fell,
            again.steps_on_plan,
            again.description,
        )
        np.testing.assert_array_equal(first.fall_time, again.fall_time)  # nan == nan here


def _family_classes() -> dict[str, type]:
    return {family.config.model_fields["family"].default: family.config for family in registered()}


def test_the_one_schema_description_names_every_key_and_default() -> None:
    """configs/scenarios/README.md against the models that validate the files."""
    import re

    from envs.scenarios import Suite

    text = (SCENARIOS_DIR / "README.md").read_text()
    rows = {
        match.group(1): line
        for line in text.splitlines()
        if (match := re.match(r"\| `([a-z_]+)` \(", line))
    }
    classes = _family_classes()
    assert set(classes) == set(FAMILIES) == set(rows)
    for family, cls in classes.items():
        row = rows[family]
        assert f"`{cls.__module__}.{cls.__name__}`" in row
        for name, field in cls.model_fields.items():
            if name == "family":
                continue
            assert f"`{name}`" in row, (family, name)
            default = field.default
            if isinstance(default, float) and not field.is_required():
                shown = f"{default:g}"
                if f"`{name}` ({shown})" not in row and f"`{name}` {shown}" not in row:
                    # a default stated once for a group ("`force_n`, `duration_s` (required)")
                    assert family == "heightfield" and name in {
                        "start_x_m", "length_m", "width_m", "y_centre_m", "pad_m"
                    }, (family, name, shown)  # fmt: skip
    example = text.split("```yaml", 1)[1].split("```", 1)[0]
    for name in (*Suite.model_fields, *Scenario.model_fields):
        assert re.search(rf"^\s*(- )?{name}:", example, re.M), name


@pytest.mark.parametrize(
    ("families", "ok"),
    [
        ([{"family": "push", "force_n": 1.0, "duration_s": 0.1}] * 2, True),
        ([{"family": "landing_errors"}] * 2, True),
        ([{"family": "mass_errors"}] * 2, False),
        ([{"family": "drive_errors"}] * 2, False),
        ([{"family": "tiles"}, {"family": "heightfield", "amplitude_m": 0.01}], False),
    ],
)
def test_which_families_may_repeat_as_the_readme_says(families: list, ok: bool) -> None:
    data = {"name": "s", "families": families}
    if ok:
        assert len(Scenario.from_mapping(data).families) == 2
    else:
        with pytest.raises(ConfigError, match="families"):
            Scenario.from_mapping(data)
