"""The kernels' settings vectors and result buffers, declared by name (``envs/kernels/layouts.py``).

A setting packed one place off would be read by a kernel as another setting, silently: the
layouts make packing by field name, and a missing, unknown or misplaced setting a named
error. The shipped packers' vectors hold, under each name, the setting the name says.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from envs.correction_stage import CorrectionConfig, CorrectionStage
from envs.kernels import layouts, runtime
from envs.kernels.layouts import CORRECTION, GEOMETRY, Layout
from envs.kinematics import DEFAULT_GEOMETRY

SMALL = Layout("small", (("gain", 1), ("axis", 3), ("on", 1)))
VALUES = {"gain": 2.5, "axis": (1.0, 2.0, 3.0), "on": True}

ALL_LAYOUTS = [
    value for value in vars(layouts).values() if isinstance(value, Layout)
]  # fmt: skip


def test_offsets_follow_the_declared_order_and_sizes() -> None:
    assert [SMALL.offset(name) for name in ("gain", "axis", "on")] == [0, 1, 4]
    assert SMALL.size == 5
    np.testing.assert_array_equal(SMALL.pack(VALUES), [2.5, 1.0, 2.0, 3.0, 1.0])
    assert SMALL.view(SMALL.pack(VALUES), "axis").tolist() == [1.0, 2.0, 3.0]


@pytest.mark.parametrize("layout", ALL_LAYOUTS, ids=lambda layout: layout.name)
def test_every_layout_tiles_its_vector(layout: Layout) -> None:
    """Fields back to back from 0, none empty: every value of the vector has one name."""
    end = 0
    for field in layout.fields.values():
        assert field.offset == end and field.size > 0, field
        end += field.size
    assert end == layout.size


def test_a_missing_setting_is_a_named_error() -> None:
    with pytest.raises(ValueError, match=r"small: missing \['axis'\]"):
        SMALL.pack({"gain": 2.5, "on": True})


def test_an_unknown_setting_is_a_named_error() -> None:
    with pytest.raises(ValueError, match=r"small: unknown \['gian'\]"):
        SMALL.pack({**VALUES, "gian": 2.5})


def test_a_misplaced_setting_is_a_named_error() -> None:
    """A 3-vector given to a scalar's field (and the scalar to the vector's) is refused by
    the field's name, not shifted into the next field."""
    with pytest.raises(ValueError, match="small: field 'gain' takes 1 values, got 3"):
        SMALL.pack({**VALUES, "gain": (1.0, 2.0, 3.0), "axis": 2.5})


def test_an_unknown_field_of_a_buffer_is_a_named_error() -> None:
    with pytest.raises(ValueError, match="small: no field 'axes'"):
        SMALL.view(np.zeros(SMALL.size), "axes")


def test_a_field_declared_twice_is_refused() -> None:
    with pytest.raises(ValueError, match="field 'gain' declared twice"):
        Layout("twice", (("gain", 1), ("gain", 1)))


def test_the_correction_vector_holds_each_setting_under_its_name() -> None:
    """The correction stage's packed settings, read back by name, are the configuration's."""
    cfg = CorrectionConfig()
    stage = CorrectionStage("paper", cfg)
    packed = stage._kernel_parameters
    law, att = cfg.lmn.time_law, cfg.attitude

    def read(name: str) -> list[float]:
        return CORRECTION.view(packed, name).tolist()

    assert read("k_max") == [cfg.lmn.k_old_max, cfg.lmn.k_new_max]
    assert read("leak_time") == [law.leak_time] and read("release_time") == [law.release_time]
    assert read("limit") == [law.max_displacement, law.max_rotation]
    assert read("rate") == [law.max_rate, law.max_angular_rate]
    assert read("kp") == [att.kp] and read("kd") == [att.kd]
    assert read("max_moment") == [att.max_moment] and read("max_rate") == [att.max_rate]
    stiffness = cfg.foot_stiffness.stiffness()
    np.testing.assert_allclose(
        CORRECTION.view(packed, "lmn_compliance").reshape(6, 6) @ stiffness, np.eye(6), atol=1e-12
    )
    assert read("lmn_diagonal") == [1.0]  # the shipped stiffness is diagonal
    assert read("square_exponent") == [2.0]


def test_the_geometry_vector_holds_each_constant_under_its_name() -> None:
    g = layouts.leg_constants(DEFAULT_GEOMETRY)
    x, y, z = DEFAULT_GEOMETRY.hip_offset
    assert GEOMETRY.view(g, "hip").tolist() == [x, y, z, x, -y, z]
    assert GEOMETRY.view(g, "thigh").tolist() == [DEFAULT_GEOMETRY.thigh]
    assert GEOMETRY.view(g, "low").tolist() == DEFAULT_GEOMETRY.limits[:, 0].tolist()
    assert GEOMETRY.view(g, "high").tolist() == DEFAULT_GEOMETRY.limits[:, 1].tolist()


def test_the_cache_stamp_covers_every_file_of_the_package(tmp_path: Path) -> None:
    """A kernel reads other files' functions and the layouts' offsets: a change to any file
    of the package must make every cached kernel stale, not only its own file's."""
    for name in ("layouts.py", "correction.py"):
        (tmp_path / name).write_text("A = 1\n")
    before = runtime.sources_stamp(tmp_path)
    (tmp_path / "layouts.py").write_text("A = 2\n")
    assert runtime.sources_stamp(tmp_path) != before
    assert runtime.package_stamp() == runtime.sources_stamp(runtime.PACKAGE_DIR)


@pytest.mark.skipif(not runtime.available(), reason="numba not available")
def test_every_kernel_is_cached_under_the_package_stamp() -> None:
    from envs.kernels import correction, sensing

    for kernel in (correction.paper_correction, sensing.estimate_tick):
        locator = kernel._cache._impl.locator
        assert locator.get_source_stamp() == runtime.package_stamp()
