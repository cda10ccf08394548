"""What a disturbance family declares, once, and the registry the scenario schema reads.

A family module of this package ends with ``FAMILY = Family(...)``: its name (the
``family`` key of a scenario entry), its parameter class, how an episode's disturbance is
built from them, which parameters a distribution's magnitude factor scales
(``envs/distribution.py``), whether a factor of 0 means the family is absent, and its kind
(how often a scenario may list it). The package registers every such module on import
(``envs/disturbances/__init__.py``); everything else is derived from the registry: the
scenario schema's family entries (:data:`FamilyEntry`, validated by the ``family`` key as a
pydantic discriminated union of the registered parameter classes), the repetition rules
(``envs.scenarios.Scenario``), the scaling (``envs.distribution.scale_family``) and the
building (``envs.scenarios.build_disturbance``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Generic, Literal, TypeVar, Union, get_args

import numpy as np
from pydantic import Field, GetCoreSchemaHandler, TypeAdapter
from pydantic_core import CoreSchema, core_schema

from envs.disturbances.base import Disturbance
from estimation.config import Config

FamilyKind = Literal["terrain", "single", "repeatable"]
"""How often a scenario may list a family: ``terrain`` (shapes the ground; at most one
terrain family of any name per scenario), ``single`` (at most once) or ``repeatable``."""


class FamilyConfig(Config):
    """Base of every family's parameters: one entry of a scenario's ``families``.

    A subclass declares its discriminator ``family: Literal["<name>"] = "<name>"`` itself,
    where its fields put it: field order is the key order of saved scenario files, and a
    terrain's region fields come before it.
    """

    if TYPE_CHECKING:  # for the type checker only: a field here would come first in every dump
        family: str


ConfigT = TypeVar("ConfigT", bound=FamilyConfig)


@dataclass(frozen=True)
class Family(Generic[ConfigT]):
    """One disturbance family, as its module declares it.

    Parameters
    ----------
    name : the ``family`` key of a scenario entry (the parameter class's discriminator).
    config : the parameter class; its ``family`` field is ``Literal[name]`` with default
        ``name``.
    build : the episode's disturbance from the parameters and the family's child generator
        (``envs.scenarios.build_disturbance``). Only a family that must draw before the
        robot's spec is built (drive errors) draws from it here; the others draw in the
        hooks (``apply_to_spec``, ``reset``).
    magnitudes : parameters a distribution's magnitude factor multiplies.
    gains : parameters whose error from 1 the factor multiplies (a gain of 1.2 at a factor
        of 0.5 is 1.1).
    vanishing : whether the family is absent at a factor of 0 (a fault lasting no time is
        no fault) rather than present with zero magnitudes.
    kind : how often a scenario may list the family (:data:`FamilyKind`).
    """

    name: str
    config: type[ConfigT]
    build: Callable[[ConfigT, np.random.Generator], Disturbance]
    magnitudes: tuple[str, ...]
    gains: tuple[str, ...] = ()
    vanishing: bool = False
    kind: FamilyKind = "repeatable"

    def __post_init__(self) -> None:
        discriminator = self.config.model_fields.get("family")
        if (
            discriminator is None
            or get_args(discriminator.annotation) != (self.name,)
            or discriminator.default != self.name
        ):
            raise ValueError(
                f"family {self.name!r}: {self.config.__name__} needs the field "
                f'family: Literal["{self.name}"] = "{self.name}"'
            )
        unknown = [
            field
            for field in (*self.magnitudes, *self.gains)
            if field not in self.config.model_fields
        ]
        if unknown:
            raise ValueError(
                f"family {self.name!r}: {self.config.__name__} has no fields {unknown} "
                "(magnitudes, gains)"
            )


# Each entry has its own parameter type; Any stands for "the entry's own ConfigT".
_REGISTRY: dict[str, Family[Any]] = {}
_ADAPTERS: dict[tuple[type[FamilyConfig], ...], TypeAdapter[FamilyConfig]] = {}


def register(family: Family[ConfigT]) -> Family[ConfigT]:
    """Add ``family`` to the registry; a ``ValueError`` if its name is taken."""
    if family.name in _REGISTRY:
        raise ValueError(f"family {family.name!r} is registered already")
    _REGISTRY[family.name] = family
    return family


def unregister(name: str) -> None:
    """Remove the family called ``name`` (a test's made-up family); ``KeyError`` if absent."""
    del _REGISTRY[name]


def registered() -> tuple[Family[Any], ...]:
    """Every registered family, in registration order."""
    return tuple(_REGISTRY.values())


def family_named(name: str) -> Family[Any]:
    """The family called ``name``; a ``ValueError`` listing the known ones otherwise."""
    family = _REGISTRY.get(name)
    if family is None:
        raise ValueError(f"no disturbance family {name!r} (known: {', '.join(_REGISTRY)})")
    return family


def family_of(config: FamilyConfig) -> Family[Any]:
    """The registered family whose parameter class ``config`` is an instance of."""
    family = family_named(config.family)
    if type(config) is not family.config:
        raise ValueError(
            f"family {config.family!r} is {family.config.__name__}, got {type(config).__name__}"
        )
    return family


def _entry_adapter() -> TypeAdapter[FamilyConfig]:
    """The discriminated union of the registered parameter classes (rebuilt on a change)."""
    classes = tuple(family.config for family in _REGISTRY.values())
    adapter = _ADAPTERS.get(classes)
    if adapter is None:
        union = Union[classes]  # type: ignore[valid-type]  # noqa: UP007 (built at run time)
        adapter = TypeAdapter(Annotated[union, Field(discriminator="family")])
        _ADAPTERS.clear()  # only the registry's present state is ever asked for
        _ADAPTERS[classes] = adapter
    return adapter


class _Registered:
    """Pydantic marker: validate a family entry against the registry at validation time.

    A union fixed when ``envs.scenarios`` is imported would not see a family registered
    after it (a test's); the registry's own union gives the same checks and messages (an
    unknown ``family`` lists the known ones, a bad parameter is named under the family).
    """

    def __get_pydantic_core_schema__(
        self, source: type[Any], handler: GetCoreSchemaHandler
    ) -> CoreSchema:
        return core_schema.no_info_plain_validator_function(
            lambda value: _entry_adapter().validate_python(value),
            # each entry dumped as its own class (the declared base has no fields)
            serialization=core_schema.wrap_serializer_function_ser_schema(
                lambda value, serialize: serialize(value), schema=core_schema.any_schema()
            ),
        )


FamilyEntry = Annotated[FamilyConfig, _Registered()]
"""One family entry of a scenario, chosen by its ``family`` key among the registered ones."""
