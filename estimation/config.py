"""Typed, validated configuration: one frozen pydantic model per concern, loaded from YAML.

Every package builds its config classes on :class:`Config`, so a bad file fails on load
with a message naming the field and the value (CONTRIBUTING.md, Rules). The model defaults
are the embedded defaults; a YAML file overrides any subset of them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

ConfigT = TypeVar("ConfigT", bound="Config")


class ConfigError(ValueError):
    """A configuration file or mapping that does not validate; the message names the field."""


def read_yaml_mapping(path: str | Path) -> dict[str, Any]:
    """The mapping at the top of a YAML file; :class:`ConfigError` naming the file otherwise."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {path}") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path} is not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path} must hold a mapping at the top level")
    return data


class Config(BaseModel):
    """Base of every config model: immutable, unknown keys rejected, defaults validated."""

    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)

    @classmethod
    def from_mapping(cls: type[ConfigT], data: dict[str, Any] | None, source: str = "") -> ConfigT:
        """Validate ``data``; on failure raise :class:`ConfigError` listing each bad field."""
        try:
            return cls.model_validate(data or {})
        except ValidationError as err:
            where = f" in {source}" if source else ""
            problems = "; ".join(
                f"{'.'.join(str(p) for p in e['loc']) or '<root>'}: {e['msg']}"
                f" (got {e.get('input')!r})"
                for e in err.errors()
            )
            raise ConfigError(f"invalid {cls.__name__}{where}: {problems}") from None

    @classmethod
    def from_yaml(cls: type[ConfigT], path: str | Path, section: str | None = None) -> ConfigT:
        """Load ``path`` (optionally one top-level ``section`` of it) and validate it."""
        path = Path(path)
        data = read_yaml_mapping(path)
        if section is not None:
            data = data.get(section) or {}
            if not isinstance(data, dict):
                raise ConfigError(f"{path}: section {section!r} must be a mapping")
        return cls.from_mapping(data, source=f"{path}" + (f" [{section}]" if section else ""))

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form, for saving beside a run's outputs."""
        return self.model_dump(mode="json")
