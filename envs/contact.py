"""How a geom takes part in contact, copied from one MjSpec geom to another.

A terrain tile is the same ground as the floor (``envs/disturbances/terrain.py``); the foot
rig's floor and sole are the robot's (``envs/foot_calibration.py``). Each copy takes every
attribute of the source geom but its shape, placement, identity, looks and inertia, read off
the geom rather than listed, so a MuJoCo release that drops a contact attribute (4.2 dropped
``solmix``) or adds one (a new adhesion or solver parameter) still builds, and the copy
keeps the source's contact.
"""

from __future__ import annotations

import mujoco

__all__ = ["contact_attributes", "copy_contact"]

_NOT_CONTACT = frozenset(
    {
        "name", "classname", "id", "parent", "signature", "info", "userdata", "plugin",
        "compiler", "type", "size", "pos", "quat", "alt", "frame", "fromto", "fitscale",
        "hfieldname", "meshname", "material", "rgba", "group", "castshadow",
        "mass", "density", "typeinertia", "fluid_ellipsoid", "fluid_coefs",
    }
)  # fmt: skip


def contact_attributes(geom: mujoco.MjsGeom) -> tuple[str, ...]:
    """The attributes of ``geom`` that :func:`copy_contact` copies (module doc)."""
    return tuple(
        attr
        for attr in dir(geom)
        if not attr.startswith("_")
        and attr not in _NOT_CONTACT
        and not callable(getattr(geom, attr))
    )


def copy_contact(*, source: mujoco.MjsGeom, target: mujoco.MjsGeom) -> mujoco.MjsGeom:
    """Give ``target`` the contact of ``source``; returns ``target``."""
    for attr in contact_attributes(source):
        setattr(target, attr, getattr(source, attr))
    return target
